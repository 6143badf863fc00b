// The run's state machine. Every change of state goes through `send`, so the page can never be
// "running" and "cancelled" at once: an event a state does not accept is refused, not guessed.

export const TRANSITIONS = Object.freeze({
  idle: { run: "running" },
  running: { pause: "paused", cancel: "cancelled", finish: "done", fail: "failed" },
  paused: { resume: "running", cancel: "cancelled", fail: "failed" },
  done: { run: "running" },
  cancelled: { run: "running" },
  failed: { run: "running" },
});

export class RunState {
  constructor(onChange) {
    this.state = "idle";
    this.onChange = onChange;
  }

  can(event) {
    return event in TRANSITIONS[this.state];
  }

  /** Take `event`; returns false (and changes nothing) when the current state refuses it. */
  send(event) {
    const next = TRANSITIONS[this.state][event];
    if (!next) return false;
    const before = this.state;
    this.state = next;
    this.onChange(next, before, event);
    return true;
  }
}
