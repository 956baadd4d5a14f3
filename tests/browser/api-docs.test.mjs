// /api/docs is Swagger UI (vendored from npm swagger-ui-dist) on the server's own document:
// every operation of /api/v1/openapi.json is rendered (method and path), one of them opens to
// its parameters and responses, and nothing is loaded from outside the server.
import { assert, env, launch, shot, step } from "./lib.mjs";

const { url } = env();

const served = await (await fetch(`${url}/api/v1/openapi.json`)).json();
const METHODS = ["get", "put", "post", "delete", "patch", "options", "head", "trace"];
const operations = Object.entries(served.paths).flatMap(([path, item]) =>
  Object.keys(item)
    .filter((m) => METHODS.includes(m))
    .map((m) => `${m.toUpperCase()} ${path}`),
);
assert(operations.length >= 20, `${operations.length} operations in the document`);

const browser = await launch();
try {
  const { page, errors } = browser;
  const outside = [];
  page.on("request", (r) => {
    if (!r.url().startsWith(url) && !r.url().startsWith("data:")) outside.push(r.url());
  });
  await step("/api/docs renders every operation of the served document", async () => {
    await page.goto(`${url}/api/docs`);
    await page.waitForSelector(".opblock-summary", { timeout: 30_000 });
    const title = await page.textContent(".info .title");
    assert(title?.includes(served.info.title), `title ${JSON.stringify(title)}`);
    const rendered = await page.$$eval(".opblock-summary", (blocks) =>
      blocks.map((b) => {
        const method = b.querySelector(".opblock-summary-method")?.textContent.trim();
        const path = b.querySelector(".opblock-summary-path")?.getAttribute("data-path");
        return `${method} ${path}`;
      }),
    );
    const missing = operations.filter((op) => !rendered.includes(op));
    assert(missing.length === 0, `not rendered: ${missing.join(", ")} (rendered: ${rendered.join(", ")})`);
    assert(rendered.length === operations.length, `${rendered.length} rendered, ${operations.length} documented`);
  });
  await step("an operation opens to its parameters and responses", async () => {
    await page.click('#operations-jobs-list_jobs .opblock-summary');
    await page.waitForSelector("#operations-jobs-list_jobs .parameters", { timeout: 10_000 });
    const text = await page.textContent("#operations-jobs-list_jobs");
    for (const word of ["limit", "after", "200", "422"]) {
      assert(text.includes(word), `GET /api/v1/jobs shows no ${word}`);
    }
  });
  await step("the bearer scheme is offered (Authorize)", async () => {
    assert((await page.locator(".btn.authorize").count()) > 0, "no Authorize button");
  });
  console.log(`screenshot: ${await shot(page, "api-docs")}`);
  assert(outside.length === 0, `requests outside the server: ${outside.join(", ")}`);
  assert(errors.length === 0, `errors in the page: ${errors.join("; ")}`);
  console.log(`api docs: ${operations.length} operations rendered`);
} finally {
  await browser.close();
}
