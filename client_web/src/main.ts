import { socketUrl } from "./connection";

const status = document.getElementById("status");
if (status) status.textContent = `ASA operator client — server at ${socketUrl(new URL(location.href), "operator").host}`;
