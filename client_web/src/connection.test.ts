import { describe, expect, it } from "vitest";
import { apiUrl, backoffMs, socketUrl } from "./connection";

describe("socketUrl", () => {
  it("keeps host and token and switches to wss on https", () => {
    const url = socketUrl(new URL("https://10.0.0.5:8012/?token=abc%2F1&foo=bar"), "operator");
    expect(url.toString()).toBe("wss://10.0.0.5:8012/?token=abc%2F1&role=operator");
  });

  it("uses ws on plain http and omits a missing token", () => {
    expect(socketUrl(new URL("http://127.0.0.1:8012/experimenter")).toString()).toBe("ws://127.0.0.1:8012/");
  });
});

describe("apiUrl and backoff", () => {
  it("calls the API on the page's server with the page's token only", () => {
    const u = apiUrl(new URL("https://h:8012/experimenter?token=t%201&x=1"), "/api/episode/next");
    expect(u.toString()).toBe("https://h:8012/api/episode/next?token=t+1");
  });

  it("retries quickly at first, then every 5 s at most", () => {
    expect([0, 1, 2, 3, 10].map(backoffMs)).toEqual([250, 500, 1000, 2000, 5000]);
  });
});
