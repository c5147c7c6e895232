/**
 * The robot's camera on a page: JPEG bytes from ImageBackground messages, decoded newest-first.
 *
 * A page never decodes a backlog: while one frame of an eye is being decoded, later frames of
 * that eye replace each other and only the newest is decoded next (the server does the same
 * on its side: latency over completeness).
 */
import type { CameraImage } from "./protocol";

/** Keeps at most one decode in flight and one frame waiting per key. */
export class NewestOnly<T> {
  private busy = false;
  private waiting: T | null = null;
  /** Frames replaced before they were decoded. */
  skipped = 0;

  constructor(private readonly work: (item: T) => Promise<void>) {}

  push(item: T): void {
    if (this.busy) {
      if (this.waiting !== null) this.skipped++;
      this.waiting = item;
      return;
    }
    this.run(item);
  }

  private run(item: T): void {
    this.busy = true;
    this.work(item)
      .catch(() => undefined)
      .finally(() => {
        this.busy = false;
        const next = this.waiting;
        this.waiting = null;
        if (next !== null) this.run(next);
      });
  }
}

/** Frames per second over a sliding second, for the HUD and the telemetry. */
export class RateMeter {
  private times: number[] = [];
  tick(now = performance.now()): void {
    this.times.push(now);
    while (this.times.length > 0 && now - this.times[0] > 1000) this.times.shift();
  }
  rate(now = performance.now()): number {
    while (this.times.length > 0 && now - this.times[0] > 1000) this.times.shift();
    return this.times.length;
  }
}

/**
 * The camera for the flat pages: the newest frame into an <img> (mono, or the left eye of a
 * stereo pair), with the frame count and rate in `info`.
 */
export class ImgCamera {
  received = 0;
  shown = 0;
  readonly meter = new RateMeter();
  private url: string | null = null;
  private readonly queue: NewestOnly<CameraImage>;

  constructor(
    private readonly img: HTMLImageElement,
    private readonly info?: HTMLElement | null,
  ) {
    this.queue = new NewestOnly(async (frame) => {
      const url = URL.createObjectURL(new Blob([frame.jpeg as BlobPart], { type: "image/jpeg" }));
      const previous = this.url;
      this.url = url;
      this.img.src = url;
      await this.img.decode().catch(() => undefined);
      if (previous) URL.revokeObjectURL(previous);
      this.shown++;
      this.meter.tick();
      if (this.info) this.info.textContent = `${this.meter.rate()} fps · ${this.shown} frames`;
    });
  }

  push(images: CameraImage[]): void {
    // Mono, or the left eye: a flat page shows one image.
    const img = images.find((i) => i.layer === 0) ?? images.find((i) => i.layer === 1);
    if (!img) return;
    this.received++;
    this.queue.push(img);
  }

  clear(): void {
    this.img.removeAttribute("src");
    if (this.info) this.info.textContent = "no image";
  }
}
