// Keyboard shortcuts: Space play/pause, → step (or forward when scrubbed back), ← back 0.1 s, Home/End the first/latest sample, R reset, F fit, +/− zoom; ignored while typing in a field or with a modifier held.

/** Calls `actions[name]()` for each shortcut, then `actions.after()`. */
export function bindKeys(actions) {
  const names = {
    " ": "toggle", ArrowRight: "right", ArrowLeft: "left", Home: "home", End: "end",
    r: "reset", R: "reset", f: "fit", F: "fit", "+": "zoomIn", "=": "zoomIn", "-": "zoomOut",
  };
  document.addEventListener("keydown", (e) => {
    const tag = e.target.tagName;
    if (["INPUT", "TEXTAREA", "SELECT"].includes(tag) || e.target.isContentEditable) return;
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    // Space on a button, a link or a summary is that control's own click.
    if (e.key === " " && ["BUTTON", "SUMMARY", "A"].includes(tag)) return;
    const name = names[e.key];
    if (!name) return;
    e.preventDefault();
    actions[name]();
    actions.after?.();
  });
}
