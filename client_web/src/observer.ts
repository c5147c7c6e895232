/**
 * The observer's page (`/observer?token=…`): the robot's camera and the episode's state,
 * read-only. Its websocket joins as an observer, so nothing it could send would drive the
 * robot, and it has no buttons.
 */
import { renderEpisode, renderTelemetry, startCamera, startStatus } from "./panels";

const page = new URL(location.href);
startCamera(page, "observer");
startStatus(page, (st, rtt) => {
  renderEpisode(st, { emptyPrompt: "" });
  renderTelemetry(st, rtt);
});
