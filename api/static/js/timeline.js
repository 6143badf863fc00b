// The timeline: a time t shown on the canvas, a scrubber, play / pause / step and a speed.
// Playing advances t by speed x elapsed time on each animation frame; the page redraws from
// the field in memory, so the frame rate does not depend on the service.

export class Timeline {
  constructor(onTime) {
    this.onTime = onTime;
    this.t = 0;
    this.end = 0;
    this.playing = false;
    this.slider = document.getElementById("time");
    this.label = document.getElementById("time-label");
    this.playButton = document.getElementById("play");
    this.speed = document.getElementById("speed");
    this.fps = document.getElementById("fps");
    this.slider.addEventListener("input", () => this.set(Number(this.slider.value)));
    this.playButton.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    document.getElementById("step").addEventListener("click", () => { this.pause(); this.set(this.t + 1); });
    document.getElementById("step-back").addEventListener("click", () => { this.pause(); this.set(this.t - 1); });
  }

  setEnd(end) {
    this.end = Math.max(0, end);
    this.slider.max = String(this.end);
    if (this.t > this.end) this.set(this.end);
    else this.showLabel();
  }

  set(t) {
    this.t = Math.max(0, Math.min(this.end, Math.round(t)));
    this.slider.value = String(this.t);
    this.showLabel();
    this.onTime(this.t);
  }

  showLabel() {
    this.label.textContent = `t = ${this.t} / ${this.end}`;
  }

  play() {
    if (this.t >= this.end) this.set(0);
    this.playing = true;
    this.playButton.textContent = "Pause";
    let last = performance.now();
    let carried = 0;
    let frames = 0;
    let since = last;
    const frame = (now) => {
      if (!this.playing) return;
      carried += ((now - last) / 1000) * Number(this.speed.value);
      last = now;
      const whole = Math.floor(carried);
      carried -= whole;
      if (whole > 0) this.set(this.t + whole);
      else this.onTime(this.t); // a frame is drawn even between steps: the count is honest
      frames += 1;
      if (now - since >= 1000) {
        this.fps.textContent = `${Math.round((frames * 1000) / (now - since))} fps`;
        frames = 0;
        since = now;
      }
      if (this.t >= this.end) this.pause();
      else requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
  }

  pause() {
    this.playing = false;
    this.playButton.textContent = "Play";
  }
}
