// /api/docs (web/api-docs.html): Swagger UI on the server's own OpenAPI document. "Authorize"
// takes the server's token (the document's bearer scheme) for "Try it out" on writes. Swagger
// UI's bundle is a classic script that defines the global `SwaggerUIBundle`.
/* global SwaggerUIBundle */
SwaggerUIBundle({
  url: "/api/v1/openapi.json",
  dom_id: "#swagger-ui",
  deepLinking: true,
  // No call to an online validator: the page works without internet.
  validatorUrl: null,
});
