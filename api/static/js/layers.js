// What is drawn over the cells, one layer per thing: the live run, the compared routes.
// Later additions (probability shading, several agents, margins) are more layers, not rewrites.

import { COLOURS, routeColour } from "./colors.js";
import { dot, polyline } from "./draw.js";

/** Positions at t = 0, 1, ... from the intervals so far (each runs its plan for `executed` moves). */
export function trajectoryOf(intervals) {
  const out = [];
  for (const interval of intervals) {
    for (let j = 0; j <= interval.executed && j < interval.plan.length; j++) {
      out[interval.start_time + j] = interval.plan[j];
    }
  }
  return out.filter(Boolean);
}

/** The interval being executed at time t (the last one begun by t). */
export function intervalAt(intervals, t) {
  let found = null;
  for (const interval of intervals) if (interval.start_time <= t) found = interval;
  return found;
}

export class RunLayer {
  constructor() {
    this.id = "run";
    this.clear();
  }

  clear() {
    this.planner = "adaptive";
    this.intervals = [];
    this.result = null;
  }

  get trajectory() {
    return this.result ? this.result.trajectory : trajectoryOf(this.intervals);
  }

  get lastTime() {
    return Math.max(0, this.trajectory.length - 1);
  }

  draw(ctx, view, t) {
    const trajectory = this.trajectory;
    if (trajectory.length === 0) return;
    const colour = routeColour(this.planner, 0);
    const current = intervalAt(this.intervals, t);
    if (current) polyline(ctx, view, current.plan, { colour, width: 2, dash: [6, 4] });
    const upTo = Math.min(t, trajectory.length - 1);
    polyline(ctx, view, trajectory.slice(0, upTo + 1), { colour, width: 3 });
    dot(ctx, view, trajectory[upTo], colour, Math.max(3, view.cell * 0.45));
  }
}

export class CompareLayer {
  constructor() {
    this.id = "compare";
    this.runs = []; // [{planner, result}]
  }

  draw(ctx, view, t) {
    // Widest first, so a route that another one covers still shows at its edges.
    const widths = [9, 6, 3];
    this.runs.forEach((run, i) => {
      const colour = routeColour(run.planner, i);
      const trajectory = run.result.trajectory;
      polyline(ctx, view, trajectory, { colour, width: widths[i] ?? 2 });
      const upTo = Math.min(t, trajectory.length - 1);
      if (upTo >= 0) dot(ctx, view, trajectory[upTo], colour, Math.max(2.5, view.cell * 0.35));
    });
  }
}


/**
 * The map the current plan was made on: what the planner predicted for its horizon, from
 * what it knew then (the obstacles, and the surprises that had come by the interval's start).
 * Fetched from POST /v1/predict once per interval and kept.
 */
export class PredictionLayer {
  constructor(fetchPrediction) {
    this.id = "prediction";
    this.visible = false;
    this.fetchPrediction = fetchPrediction; // (interval) => Promise<string[]>
    this.clear();
  }

  clear() {
    this.intervals = [];
    this.cache = new Map(); // "start:horizon" -> rows, or null while asked
  }

  draw(ctx, view, t, field) {
    if (!this.visible) return;
    const current = intervalAt(this.intervals, t);
    if (!current) return;
    const key = `${current.start_time}:${current.horizon}`;
    if (!this.cache.has(key)) {
      this.cache.set(key, null);
      this.fetchPrediction(current).then((rows) => {
        this.cache.set(key, rows);
        this.onReady?.();
      }, () => this.cache.delete(key));
      return;
    }
    const rows = this.cache.get(key);
    if (!rows) return;
    // Only what is still to come: cells occupied by t already show their own colour.
    const taken = (x, y) => field && field.times[y * view.width + x] <= t;
    ctx.fillStyle = COLOURS.predicted;
    rows.forEach((row, y) => {
      for (let x = 0; x < row.length; x++) {
        if (row[x] === "@" && !taken(x, y)) ctx.fillRect(x * view.cell, y * view.cell, view.cell, view.cell);
      }
    });
  }
}
