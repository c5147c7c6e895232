import { describe, expect, it } from "vitest";
import { socketUrl } from "./connection";

describe("socketUrl", () => {
  it("keeps host and token and switches to wss on https", () => {
    const url = socketUrl(new URL("https://10.0.0.5:8012/?token=abc%2F1&foo=bar"), "operator");
    expect(url.toString()).toBe("wss://10.0.0.5:8012/?token=abc%2F1&role=operator");
  });

  it("uses ws on plain http and omits a missing token", () => {
    expect(socketUrl(new URL("http://127.0.0.1:8012/experimenter")).toString()).toBe("ws://127.0.0.1:8012/");
  });
});
