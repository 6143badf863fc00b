// Files opened from disk and parsed here, in the browser: the service itself reads no files.

import { ModelError, wallsFromRows } from "./model.js";

/** A MovingAI `.map`: "type", "height H", "width W", "map", then H rows of W characters. */
export function parseMovingAI(text) {
  const lines = text.split(/\r?\n/);
  const header = {};
  let at = 0;
  for (; at < lines.length; at++) {
    const line = lines[at].trim();
    if (line.toLowerCase() === "map") break;
    if (!line) continue;
    const [key, value] = line.split(/\s+/, 2);
    header[key.toLowerCase()] = value;
  }
  if (at === lines.length) throw new ModelError('a MovingAI map has a line "map" before its rows');
  const height = Number.parseInt(header.height, 10);
  const width = Number.parseInt(header.width, 10);
  if (!(height > 0) || !(width > 0)) {
    throw new ModelError(`the map header needs height and width, got ${JSON.stringify(header)}`);
  }
  const rows = lines.slice(at + 1, at + 1 + height).map((r) => r.replace(/\s+$/, ""));
  if (rows.length < height) throw new ModelError(`the map says ${height} rows, it has ${rows.length}`);
  const grid = wallsFromRows(rows, "map");
  if (grid.width !== width) throw new ModelError(`the map says width ${width}, its rows have ${grid.width}`);
  return grid;
}

const ASC_KEYS = new Set([
  "ncols", "nrows", "xllcorner", "yllcorner", "xllcenter", "yllcenter", "cellsize", "nodata_value",
  "dx", "dy",
]);

/**
 * An ESRI ASCII grid of arrival times: {width, height, arrival} with `null` where NODATA.
 * Row 0 is the file's first (northern) row, as in `walls`.
 */
export function parseEsriAscii(text) {
  const tokens = text.split(/\s+/).filter(Boolean);
  const header = {};
  let at = 0;
  while (at + 1 < tokens.length && ASC_KEYS.has(tokens[at].toLowerCase())) {
    header[tokens[at].toLowerCase()] = Number(tokens[at + 1]);
    at += 2;
  }
  const width = header.ncols;
  const height = header.nrows;
  if (!Number.isInteger(width) || !Number.isInteger(height) || width < 1 || height < 1) {
    throw new ModelError("an ESRI ASCII grid starts with ncols and nrows");
  }
  const values = tokens.slice(at);
  if (values.length !== width * height) {
    throw new ModelError(`the grid says ${width}x${height} = ${width * height} values, it has ${values.length}`);
  }
  const nodata = header.nodata_value;
  const arrival = [];
  for (let y = 0; y < height; y++) {
    const row = [];
    for (let x = 0; x < width; x++) {
      const v = Number(values[y * width + x]);
      if (Number.isNaN(v)) throw new ModelError(`row ${y}, column ${x}: ${values[y * width + x]} is not a number`);
      row.push(v === nodata ? null : v);
    }
    arrival.push(row);
  }
  return { width, height, arrival };
}

/** A file's text, read by the browser. */
export function readText(file) {
  return file.text();
}
