// Errors shown where they belong: the service names a field (obstacles[2].rate) and the page
// puts the message beside the control carrying that data-field, trimming the path
// (obstacles[2].rate -> obstacles[2] -> obstacles) until some control matches.

import { el } from "./forms.js";

const box = () => document.getElementById("error");

export function clearErrors() {
  const main = box();
  main.hidden = true;
  main.textContent = "";
  for (const note of document.querySelectorAll(".field-error")) note.remove();
  for (const bad of document.querySelectorAll('[aria-invalid="true"]')) bad.removeAttribute("aria-invalid");
}

/** Shorter paths of `field`: a.b[2].c, a.b[2], a.b, a. */
export function fieldPaths(field) {
  const out = [];
  let path = field;
  while (path) {
    out.push(path);
    const cut = Math.max(path.lastIndexOf("."), path.lastIndexOf("["));
    path = cut > 0 ? path.slice(0, cut) : "";
  }
  return out;
}

export function controlFor(field) {
  for (const path of fieldPaths(field)) {
    const found = document.querySelector(`[data-field="${CSS.escape(path)}"]`);
    if (found) return found;
  }
  return null;
}

/** Show `error` ({code, message, field}) in the error box and beside its control. */
export function showError(error) {
  // A bug of the page itself, not an answer of the service: keep its stack for whoever debugs.
  if (error instanceof Error && !error.code) console.error(error.stack);
  clearErrors();
  const { code = "ERROR", message = String(error), field = null } = error || {};
  const main = box();
  main.hidden = false;
  main.textContent = field ? `${code} at ${field}: ${message}` : `${code}: ${message}`;
  if (!field) return;
  const control = controlFor(field);
  if (!control) return;
  for (let open = control.closest("details"); open; open = open.parentElement?.closest("details")) open.open = true;
  control.setAttribute("aria-invalid", "true");
  const note = el("div", { class: "field-error", "data-testid": "field-error", "data-for": field, role: "alert", text: message });
  control.insertAdjacentElement("afterend", note);
  control.scrollIntoView({ block: "nearest" });
}
