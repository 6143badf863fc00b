// Keeping a scenario: downloads, a share link holding the scenario in the URL fragment (never
// sent to a server), and the last scenario in the browser's local storage.

const STORAGE_KEY = "caplan.playground.scenario";
const FRAGMENT = "z="; // deflate + base64url

export function download(name, blob) {
  const url = URL.createObjectURL(blob);
  const link = document.createElement("a");
  link.href = url;
  link.download = name;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

export function jsonBlob(value) {
  return new Blob([JSON.stringify(value, null, 1)], { type: "application/json" });
}

function toBase64Url(bytes) {
  let text = "";
  for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(text).replaceAll("+", "-").replaceAll("/", "_").replace(/=+$/, "");
}

function fromBase64Url(text) {
  const plain = atob(text.replaceAll("-", "+").replaceAll("_", "/"));
  return Uint8Array.from(plain, (c) => c.charCodeAt(0));
}

async function through(stream, bytes) {
  const piped = new Blob([bytes]).stream().pipeThrough(stream);
  return new Uint8Array(await new Response(piped).arrayBuffer());
}

export async function shareFragment(scenario) {
  const packed = await through(new CompressionStream("deflate"), new TextEncoder().encode(JSON.stringify(scenario)));
  return `#${FRAGMENT}${toBase64Url(packed)}`;
}

/** The scenario in a share link's fragment, or null when there is none. */
export async function scenarioFromFragment(hash) {
  if (!hash.startsWith(`#${FRAGMENT}`)) return null;
  const bytes = await through(new DecompressionStream("deflate"), fromBase64Url(hash.slice(FRAGMENT.length + 1)));
  return JSON.parse(new TextDecoder().decode(bytes));
}

export function remember(scenario) {
  try {
    localStorage.setItem(STORAGE_KEY, JSON.stringify(scenario));
  } catch {
    // Storage full or disabled: the page works on, it only forgets.
  }
}

export function recall() {
  try {
    const text = localStorage.getItem(STORAGE_KEY);
    return text ? JSON.parse(text) : null;
  } catch {
    return null;
  }
}
