// The canvas. One pixel per cell is composed in an ImageData (walls, the occupancy at time t),
// scaled up without smoothing, then the layers (routes, plans, the robot) are drawn on top.
// Shading a time needs only the field T already in memory: no request per frame.

import { COLOURS, fieldPalette, bandOf } from "./colors.js";

export class Canvas {
  constructor(canvas, maxPixels = 720) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.maxPixels = maxPixels;
    this.offscreen = document.createElement("canvas");
    this.layers = []; // [{id, draw(ctx, view, t, field)}], drawn in order
    this.field = null;
    this.frameMs = 0; // mean cost of a frame, for the fps readout and its test
    this.frames = 0;
  }

  /** Fit the canvas to a grid of width x height cells. */
  fit(width, height) {
    const cell = Math.max(1, Math.floor(Math.min(this.maxPixels / width, this.maxPixels / height)));
    this.view = { width, height, cell };
    if (this.canvas.width !== width * cell) this.canvas.width = width * cell;
    if (this.canvas.height !== height * cell) this.canvas.height = height * cell;
    this.offscreen.width = width;
    this.offscreen.height = height;
    this.image = new ImageData(width, height);
    if (this.field && (this.field.width !== width || this.field.height !== height)) this.setField(null, 0);
  }

  /** The field T and the last time shown, which fixes the colour bands (as in the PNG). */
  setField(field, endTime) {
    this.field = field;
    this.endTime = endTime;
    if (!field) return;
    const palette = fieldPalette(endTime);
    this.cellColour = new Uint32Array(field.times.length); // packed RGBA per cell once occupied
    for (let i = 0; i < field.times.length; i++) {
      const [r, g, b] = palette[bandOf(field.times[i], endTime)];
      this.cellColour[i] = (255 << 24) | (b << 16) | (g << 8) | r;
    }
  }

  /** The cell under a mouse event, or null. */
  cellAt(event) {
    const box = this.canvas.getBoundingClientRect();
    const scale = this.canvas.width / box.width;
    const x = Math.floor(((event.clientX - box.left) * scale) / this.view.cell);
    const y = Math.floor(((event.clientY - box.top) * scale) / this.view.cell);
    return x >= 0 && y >= 0 && x < this.view.width && y < this.view.height ? [x, y] : null;
  }

  render(model, t) {
    const began = performance.now();
    this.paintCells(model, t);
    const { ctx, view } = this;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.offscreen, 0, 0, view.width * view.cell, view.height * view.cell);
    if (view.cell >= 8) this.gridLines();
    drawSeeds(ctx, view, model);
    for (const layer of this.layers) layer.draw(ctx, view, t, this.field);
    drawMarker(ctx, view, model.start, COLOURS.start, "S");
    drawMarker(ctx, view, model.goal, COLOURS.goal, "G");
    const spent = performance.now() - began;
    this.frames += 1;
    this.frameMs += (spent - this.frameMs) / Math.min(this.frames, 30);
    this.canvas.dataset.frameMs = this.frameMs.toFixed(3); // the cost a frame takes, for its test
  }

  paintCells(model, t) {
    const pixels = new Uint32Array(this.image.data.buffer);
    const field = this.field;
    const free = COLOURS.freePacked;
    const wall = COLOURS.wallPacked;
    const walls = model.walls;
    if (field && field.times.length === pixels.length) {
      const times = field.times;
      const colour = this.cellColour;
      for (let i = 0; i < pixels.length; i++) {
        pixels[i] = walls[i] ? wall : times[i] <= t ? colour[i] : free;
      }
    } else {
      for (let i = 0; i < pixels.length; i++) pixels[i] = walls[i] ? wall : free;
    }
    this.offscreen.getContext("2d").putImageData(this.image, 0, 0);
  }

  gridLines() {
    const { ctx, view } = this;
    ctx.strokeStyle = "rgba(0,0,0,0.08)";
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let x = 0; x <= view.width; x++) {
      ctx.moveTo(x * view.cell + 0.5, 0);
      ctx.lineTo(x * view.cell + 0.5, view.height * view.cell);
    }
    for (let y = 0; y <= view.height; y++) {
      ctx.moveTo(0, y * view.cell + 0.5);
      ctx.lineTo(view.width * view.cell, y * view.cell + 0.5);
    }
    ctx.stroke();
  }
}

export function centre(view, [x, y]) {
  return [(x + 0.5) * view.cell, (y + 0.5) * view.cell];
}

/** A polyline through cell centres. */
export function polyline(ctx, view, cells, { colour, width = 2, dash = [] }) {
  if (cells.length < 2) return;
  ctx.save();
  ctx.strokeStyle = colour;
  ctx.lineWidth = width;
  ctx.lineJoin = "round";
  ctx.lineCap = "round";
  ctx.setLineDash(dash);
  ctx.beginPath();
  cells.forEach((c, i) => {
    const [px, py] = centre(view, c);
    if (i === 0) ctx.moveTo(px, py);
    else ctx.lineTo(px, py);
  });
  ctx.stroke();
  ctx.restore();
}

export function dot(ctx, view, c, colour, radius) {
  const [px, py] = centre(view, c);
  ctx.beginPath();
  ctx.arc(px, py, radius, 0, 2 * Math.PI);
  ctx.fillStyle = colour;
  ctx.fill();
  ctx.lineWidth = 1.5;
  ctx.strokeStyle = COLOURS.ink;
  ctx.stroke();
}

function drawMarker(ctx, view, c, colour, letter) {
  const size = Math.max(view.cell, 10);
  const [px, py] = centre(view, c);
  ctx.fillStyle = colour;
  ctx.strokeStyle = COLOURS.ink;
  ctx.lineWidth = 1.5;
  ctx.fillRect(px - size / 2, py - size / 2, size, size);
  ctx.strokeRect(px - size / 2, py - size / 2, size, size);
  if (size >= 14) {
    ctx.fillStyle = COLOURS.ink;
    ctx.font = `bold ${Math.floor(size * 0.6)}px sans-serif`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(letter, px, py + 1);
  }
}

/** Seeds: obstacles known from the start outlined in ink, surprises in their own colour. */
function drawSeeds(ctx, view, model) {
  const outline = (cells, colour) => {
    ctx.strokeStyle = colour;
    ctx.lineWidth = Math.max(1, view.cell / 6);
    for (const [x, y] of cells) ctx.strokeRect(x * view.cell + 1, y * view.cell + 1, view.cell - 2, view.cell - 2);
  };
  for (const o of model.obstacles) outline(o.cells, COLOURS.ink);
  for (const e of model.events) if (e.type === "add_obstacle") outline(e.obstacle.cells, COLOURS.surprise);
}
