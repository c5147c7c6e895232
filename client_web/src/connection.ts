/**
 * Where the page's websocket goes. Every ASA page is served with `?token=` and the socket
 * must carry the same token, or the server refuses the upgrade; a page opened over https
 * must use wss, or the headset's browser blocks the connection as mixed content.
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
