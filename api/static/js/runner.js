// A live run: the stream's intervals are queued as they arrive and revealed one by one at the
// chosen pace, so a person can follow the replanning; pause holds the reveal, cancel aborts the
// request (the service stops planning when nobody reads).

import { planStream } from "./api.js";
import { RunState } from "./state.js";

export class Runner {
  /** hooks: {onState(state), onInterval(interval, index), onResult(result), onError(error)} */
  constructor(hooks) {
    this.hooks = hooks;
    this.machine = new RunState((state) => hooks.onState(state));
    this.paceMs = 150;
    this.reset();
  }

  reset() {
    this.queue = [];
    this.result = null;
    this.streamEnded = false;
    this.controller = null;
    this.timer = null;
  }

  get state() {
    return this.machine.state;
  }

  start(scenario) {
    if (!this.machine.send("run")) return;
    clearTimeout(this.timer);
    this.reset();
    const controller = new AbortController();
    this.controller = controller;
    planStream(scenario, (line) => this.receive(line, controller), controller.signal)
      .then(() => {
        if (controller !== this.controller) return;
        this.streamEnded = true;
        this.reveal();
      })
      .catch((err) => {
        if (err.name === "AbortError" || controller !== this.controller) return;
        this.fail(err);
      });
  }

  receive(line, controller) {
    if (controller !== this.controller) return; // a cancelled run still talking
    if (line.type === "interval") this.queue.push(line);
    else if (line.type === "result") this.result = line.result;
    else if (line.type === "error") this.queue.push(line);
    this.reveal();
  }

  /** Show the next queued line when running and the pace allows; finish when all is shown. */
  reveal() {
    if (this.state !== "running" || this.timer !== null) return;
    const line = this.queue.shift();
    if (line === undefined) {
      if (this.streamEnded) this.finish();
      return;
    }
    if (line.type === "error") {
      this.fail(line.error);
      return;
    }
    this.hooks.onInterval(line.interval, line.index);
    this.timer = setTimeout(() => {
      this.timer = null;
      this.reveal();
    }, this.paceMs);
  }

  finish() {
    if (this.result === null) {
      this.fail({ code: "NO_RESULT", message: "the stream ended without a result", field: null });
      return;
    }
    if (this.machine.send("finish")) this.hooks.onResult(this.result);
  }

  fail(error) {
    if (this.machine.send("fail")) this.hooks.onError(error);
  }

  pause() {
    this.machine.send("pause");
  }

  resume() {
    if (this.machine.send("resume")) this.reveal();
  }

  cancel() {
    if (!this.machine.send("cancel")) return;
    clearTimeout(this.timer);
    this.controller?.abort();
    this.reset();
  }
}
