/**
 * Where the page's websocket and API calls go, and a socket that comes back by itself.
 *
 * Every ASA page is served with `?token=` and the socket must carry the same token, or the
 * server refuses the upgrade; a page opened over https must use wss, or the headset's browser
 * blocks the connection as mixed content.
 */
export function socketUrl(page: URL, role?: string): URL {
  const ws = new URL("/", page);
  ws.protocol = page.protocol === "https:" ? "wss:" : "ws:";
  ws.search = "";
  const token = page.searchParams.get("token");
  if (token !== null) ws.searchParams.set("token", token);
  if (role !== undefined) ws.searchParams.set("role", role);
  return ws;
}

/** An API URL on the page's server with the page's token. */
export function apiUrl(page: URL, path: string): URL {
  const url = new URL(path, page);
  url.search = "";
  const token = page.searchParams.get("token");
  if (token !== null) url.searchParams.set("token", token);
  return url;
}

/** Reconnect delays: quick at first (a server restart), then at most every 5 s. */
export function backoffMs(attempt: number): number {
  return Math.min(5000, 250 * 2 ** Math.max(0, attempt));
}

/**
 * Above this many bytes waiting in the socket, a pose is dropped instead of queued: a stale
 * pose that arrives late is worse than none (the server's deadman holds the arms meanwhile).
 */
export const MAX_BUFFERED_BYTES = 64 * 1024;

export type ConnState = "connecting" | "open" | "closed" | "refused";

/**
 * A binary websocket that reconnects with backoff. `send` never queues behind a slow link
 * (see MAX_BUFFERED_BYTES) and reports whether the message went out.
 */
export class Link {
  private ws: WebSocket | null = null;
  private attempt = 0;
  private stopped = false;
  state: ConnState = "connecting";
  /** Messages dropped because the socket was closed or backed up. */
  dropped = 0;

  constructor(
    private readonly url: URL,
    private readonly handlers: {
      onMessage: (bytes: Uint8Array) => void;
      onState?: (s: ConnState) => void;
      onOpen?: (link: Link) => void;
    },
  ) {
    this.open();
  }

  private setState(s: ConnState) {
    this.state = s;
    this.handlers.onState?.(s);
  }

  private open() {
    if (this.stopped) return;
    this.setState("connecting");
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    let opened = false;
    ws.onopen = () => {
      opened = true;
      this.attempt = 0;
      this.setState("open");
      this.handlers.onOpen?.(this);
    };
    ws.onmessage = (e) => {
      if (e.data instanceof ArrayBuffer) this.handlers.onMessage(new Uint8Array(e.data));
    };
    ws.onclose = () => {
      this.ws = null;
      if (this.stopped) return;
      // A socket refused before opening (wrong token, operator seat taken) keeps retrying,
      // but slowly, and says so.
      this.setState(opened ? "closed" : "refused");
      setTimeout(() => this.open(), backoffMs(this.attempt++));
    };
  }

  send(bytes: Uint8Array): boolean {
    const ws = this.ws;
    if (!ws || ws.readyState !== WebSocket.OPEN || ws.bufferedAmount > MAX_BUFFERED_BYTES) {
      this.dropped++;
      return false;
    }
    ws.send(bytes);
    return true;
  }

  close() {
    this.stopped = true;
    this.ws?.close();
  }
}
