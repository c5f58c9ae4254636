// The timeline: play / pause, the playback speed (0.25x to 4x), a slider to scrub, the time.
//
//   playing:  t += speed * (wall seconds since the last tick), stopping at the span's end
//   slider:   its value is t (step 1 ms); moving it pauses and seeks
//   following (live mode): t is the latest record's time at every tick; scrubbing stops
//             following, playing up to the latest record resumes it
//
// onSeek(t) is called whenever t changes (by a tick, the slider or seek()).

export const kSpeeds = [0.25, 0.5, 1, 2, 4];

export class Timeline {
  constructor({playButton, speedSelect, slider, label}, onSeek) {
    this.playButton = playButton;
    this.speedSelect = speedSelect;
    this.slider = slider;
    this.label = label;
    this.onSeek = onSeek;
    this.t = 0;
    this.span = [0, 0];
    this.playing = false;
    this.following = false;
    this.live = false;
    this.speed = 1;
    for (const s of kSpeeds) {
      const option = document.createElement('option');
      option.value = String(s);
      option.textContent = `${s}x`;
      option.selected = s === 1;
      speedSelect.appendChild(option);
    }
    speedSelect.addEventListener('change', () => this.setSpeed(Number(speedSelect.value)));
    playButton.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    slider.addEventListener('input', () => {
      this.pause();
      this.following = false;
      this.seek(Number(slider.value));
    });
  }

  setSpan(t0, t1) {
    this.span = [t0, t1];
    this.slider.min = String(t0);
    this.slider.max = String(t1);
    this.slider.step = '0.001';
  }

  setSpeed(s) {
    if (!kSpeeds.includes(s)) throw new Error(`speed ${s} is not one of ${kSpeeds.join(', ')}`);
    this.speed = s;
    this.speedSelect.value = String(s);
  }

  play() {
    if (this.t >= this.span[1]) this.seek(this.span[0]);
    this.playing = true;
    this.lastWall = null;
    this.playButton.textContent = 'pause';
  }

  pause() {
    this.playing = false;
    this.playButton.textContent = 'play';
  }

  // Moves to t. `wall_ms` (from a tick) lets the slider and the label lag by up to 100 ms:
  // repainting them every animation frame costs a software renderer more than the scene.
  seek(t, wall_ms = null) {
    this.t = Math.min(Math.max(t, this.span[0]), this.span[1]);
    if (wall_ms === null || !(wall_ms - this.lastDom < 100)) {
      this.slider.value = String(this.t);
      this.label.textContent = `${this.t.toFixed(2)} s / ${this.span[1].toFixed(2)} s`;
      this.lastDom = wall_ms === null ? -Infinity : wall_ms;
    }
    this.onSeek(this.t);
  }

  // Called once an animation frame with the wall clock in ms.
  tick(wall_ms) {
    if (this.following) {
      this.seek(this.span[1], wall_ms);
      return;
    }
    if (!this.playing) return;
    if (this.lastWall !== null) {
      const t = this.t + this.speed * (wall_ms - this.lastWall) / 1000;
      if (t >= this.span[1]) {
        this.seek(this.span[1]);
        if (this.live) this.following = true;  // caught up with a live stream: follow it again
        else this.pause();
      } else {
        this.seek(t, wall_ms);
      }
    }
    this.lastWall = wall_ms;
  }
}
