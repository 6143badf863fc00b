// The editable scenario: a grid of walls, start, goal, obstacles, events, planner and robot.
// Fields the page does not edit (hazards, limits, and whatever later versions add: ensembles,
// agents, margins) are kept in `extra` and sent back unchanged, so they survive a round trip.

const PASSABLE = new Set([".", "G", "S"]);
const BLOCKED = new Set(["@", "O", "T", "W"]);
const EDITED = new Set([
  "name", "description", "grid", "start", "goal", "obstacles", "events", "planner", "robot",
]);

export class ModelError extends Error {
  constructor(message, field = null) {
    super(message);
    this.code = "INVALID_FILE"; // found by the page's own reading, before the service sees it
    this.field = field;
  }
}

export class Model {
  constructor(width, height) {
    this.name = "Untitled";
    this.description = "";
    this.width = width;
    this.height = height;
    this.walls = new Uint8Array(width * height);
    this.start = [0, 0];
    this.goal = [width - 1, height - 1];
    this.obstacles = [];
    this.events = [];
    this.planner = { name: "adaptive" };
    this.robot = {};
    this.extra = {};
  }

  index(x, y) {
    return y * this.width + x;
  }

  inside(x, y) {
    return x >= 0 && y >= 0 && x < this.width && y < this.height;
  }

  isWall(x, y) {
    return this.walls[this.index(x, y)] === 1;
  }

  setWall(x, y, on) {
    if (this.inside(x, y)) this.walls[this.index(x, y)] = on ? 1 : 0;
  }

  /** Resize keeping what fits; start, goal and seeds are pulled back onto the grid. */
  resize(width, height) {
    const walls = new Uint8Array(width * height);
    for (let y = 0; y < Math.min(height, this.height); y++) {
      for (let x = 0; x < Math.min(width, this.width); x++) {
        walls[y * width + x] = this.walls[this.index(x, y)];
      }
    }
    this.width = width;
    this.height = height;
    this.walls = walls;
    const clamp = ([x, y]) => [Math.min(x, width - 1), Math.min(y, height - 1)];
    this.start = clamp(this.start);
    this.goal = clamp(this.goal);
    const keep = (cells) => cells.filter(([x, y]) => this.inside(x, y));
    for (const o of this.obstacles) o.cells = keep(o.cells);
    this.obstacles = this.obstacles.filter((o) => o.cells.length > 0);
    this.events = this.events.filter(
      (e) => e.type !== "add_obstacle" || (e.obstacle.cells = keep(e.obstacle.cells)).length > 0,
    );
  }

  /** The obstacle (index) whose seed holds (x, y), or -1. */
  obstacleAt(x, y) {
    return this.obstacles.findIndex((o) => o.cells.some(([cx, cy]) => cx === x && cy === y));
  }

  addObstacle(x, y, rate = 0.25) {
    const used = new Set(this.obstacles.map((o) => String(o.id)));
    let n = this.obstacles.length;
    while (used.has(`o${n}`)) n++;
    this.obstacles.push({ id: `o${n}`, cells: [[x, y]], rate });
    return this.obstacles.length - 1;
  }

  addSurprise(x, y, at, rate = 0.25) {
    this.events.push({ at, type: "add_obstacle", obstacle: { id: `s${this.events.length}`, cells: [[x, y]], rate } });
  }

  addGoalMove(x, y, at) {
    this.events.push({ at, type: "move_goal", goal: [x, y] });
  }

  /** The scenario JSON (SPEC sections 1-5), walls as rows or, when sparse, as a list. */
  toScenario() {
    const scenario = { name: this.name };
    if (this.description) scenario.description = this.description;
    scenario.grid = this.gridJSON();
    scenario.start = [...this.start];
    scenario.goal = [...this.goal];
    scenario.obstacles = structuredClone(this.obstacles);
    if (this.events.length) scenario.events = structuredClone(this.events);
    scenario.planner = structuredClone(this.planner);
    if (Object.keys(this.robot).length) scenario.robot = structuredClone(this.robot);
    return { ...scenario, ...structuredClone(this.extra) };
  }

  gridJSON() {
    let count = 0;
    for (const w of this.walls) count += w;
    if (count * 20 < this.walls.length) {
      const blocked = [];
      for (let i = 0; i < this.walls.length; i++) {
        if (this.walls[i]) blocked.push([i % this.width, Math.floor(i / this.width)]);
      }
      return { width: this.width, height: this.height, blocked };
    }
    const rows = [];
    for (let y = 0; y < this.height; y++) {
      let row = "";
      for (let x = 0; x < this.width; x++) row += this.walls[this.index(x, y)] ? "@" : ".";
      rows.push(row);
    }
    return { walls: rows };
  }

  static fromScenario(data) {
    if (!data || typeof data !== "object" || Array.isArray(data)) {
      throw new ModelError("a scenario is a JSON object");
    }
    const { width, height, walls } = readGrid(data.grid);
    const model = new Model(width, height);
    model.walls = walls;
    model.name = String(data.name ?? "Untitled");
    model.description = String(data.description ?? "");
    model.start = cell(data.start, "start");
    model.goal = cell(data.goal, "goal");
    model.obstacles = structuredClone(data.obstacles ?? []);
    model.events = structuredClone(data.events ?? []);
    model.planner = structuredClone(data.planner ?? { name: "adaptive" });
    model.robot = structuredClone(data.robot ?? {});
    for (const [key, value] of Object.entries(data)) {
      if (!EDITED.has(key)) model.extra[key] = structuredClone(value);
    }
    return model;
  }
}

function cell(value, field) {
  if (!Array.isArray(value) || value.length !== 2 || !value.every(Number.isInteger)) {
    throw new ModelError(`${field} is a cell [x, y] of two integers`, field);
  }
  return [value[0], value[1]];
}

/** Walls from `grid.walls` rows or from `width`, `height`, `blocked` (SPEC section 1). */
export function readGrid(grid) {
  if (!grid || typeof grid !== "object") throw new ModelError("grid is required", "grid");
  if (Array.isArray(grid.walls)) return wallsFromRows(grid.walls, "grid.walls");
  const { width, height } = grid;
  if (!Number.isInteger(width) || !Number.isInteger(height) || width < 1 || height < 1) {
    throw new ModelError("grid needs walls, or a width and height of at least 1", "grid");
  }
  const walls = new Uint8Array(width * height);
  for (const [x, y] of grid.blocked ?? []) {
    if (x >= 0 && y >= 0 && x < width && y < height) walls[y * width + x] = 1;
  }
  return { width, height, walls };
}

/** MovingAI rows: `.` `G` `S` passable, `@` `O` `T` `W` blocked, anything else an error. */
export function wallsFromRows(rows, field) {
  if (rows.length === 0) throw new ModelError("the grid has no rows", field);
  const height = rows.length;
  const width = rows[0].length;
  const walls = new Uint8Array(width * height);
  rows.forEach((row, y) => {
    if (row.length !== width) {
      throw new ModelError(`row ${y} has ${row.length} characters, expected ${width}`, `${field}[${y}]`);
    }
    for (let x = 0; x < width; x++) {
      const c = row[x];
      if (BLOCKED.has(c)) walls[y * width + x] = 1;
      else if (!PASSABLE.has(c)) {
        throw new ModelError(
          `row ${y}, column ${x}: ${JSON.stringify(c)} is not a map character (expected . G S @ O T W)`,
          `${field}[${y}]`,
        );
      }
    }
  });
  return { width, height, walls };
}
