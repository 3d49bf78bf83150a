// The app's page: it talks to the JSON API of mmagents.web.server and nothing else.

const PAGE = crypto.randomUUID();
const $ = (selector, root = document) => root.querySelector(selector);
const $$ = (selector, root = document) => [...root.querySelectorAll(selector)];

const state = { tasks: [], robot: null, robotRequests: 0, solving: false, study: null, samples: 0, taskCleared: false, run: null };

// An element with attributes set as attributes (never parsed as markup); an SVG element
// likewise, with its text as a text node.
function element(tag, attrs = {}) {
  const node = document.createElement(tag);
  for (const [name, value] of Object.entries(attrs)) node.setAttribute(name, String(value));
  return node;
}

const SVG_NS = "http://www.w3.org/2000/svg";

function svg(tag, attrs = {}, text = null) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [name, value] of Object.entries(attrs)) node.setAttribute(name, String(value));
  if (text !== null) node.textContent = String(text);
  return node;
}

async function api(path, body) {
  const options = { headers: { "X-Page": PAGE } };
  if (body !== undefined) {
    options.method = "POST";
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(path, options);
  const text = await response.text();
  let data;
  try {
    data = JSON.parse(text);
  } catch {
    data = { error: `the app answered ${response.status}: ${text.slice(0, 200)}` };
  }
  return { ok: response.ok, status: response.status, data, headers: response.headers };
}

// --- errors beside their fields ---------------------------------------------------

function clearErrors(form) {
  for (const element of $$(`.error[data-form="${form}"]`)) element.textContent = "";
}

function showError(form, answer) {
  const field = answer.headers.get("X-Error-Field") || "";
  const slot =
    $(`.error[data-form="${form}"][data-field="${field}"]`) ||
    $(`.error[data-form="robot"][data-field="${field}"]`) ||
    $(`.error[data-form="${form}"][data-field=""]`);
  slot.textContent = answer.data.error;
}

// A decimal number as the CLI reads one (not JavaScript's "0x10" nor "Infinity").
const DECIMAL = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i;
const isDecimal = (text) => DECIMAL.test(text) && Number.isFinite(Number(text));

// A number field's text goes as a number when it is one, else as typed (the server
// names the bad value in its error).
function numberOrText(text) {
  const trimmed = text.trim();
  return isDecimal(trimmed) ? Number(trimmed) : trimmed;
}

// A list field's text (numbers split by spaces or commas) goes as a list of numbers when
// every item is one, else as typed (the server names the bad value in its error).
function numbersOrText(text) {
  const trimmed = text.trim();
  const items = trimmed.split(/[\s,]+/).filter(Boolean);
  return items.length && items.every(isDecimal) ? items.map(Number) : trimmed;
}

// --- the robot --------------------------------------------------------------------

function robotFields() {
  const path = $("#robot-path").value.trim();
  const fields = {
    robot: path || $("#robot-choice").value,
    mobile_base: $("#mobile-base").checked,
  };
  const frame = $("#ee-frame").value.trim();
  if (frame) fields.ee_frame = frame;
  return fields;
}

// The study's workers field: at most the app's cores (it refuses more), 2 by default.
async function loadLimits() {
  const { data } = await api("/api/limits");
  const workers = $("#study-form").workers;
  workers.value = String(Math.min(2, data.workers));
  workers.title = `1 to ${data.workers} (this machine's cores)`;
}

async function loadRobots() {
  const { data } = await api("/api/robots");
  const select = $("#robot-choice");
  const bundled = document.createElement("optgroup");
  bundled.label = "bundled";
  for (const name of data.bundled) bundled.append(new Option(name, name));
  select.append(bundled);
  if (data.example_robot_data.length) {
    const group = document.createElement("optgroup");
    group.label = "example-robot-data";
    for (const robot of data.example_robot_data) group.append(new Option(robot.name, robot.path));
    select.append(group);
  }
  const tasks = await api("/api/tasks");
  state.tasks = tasks.data;
  for (const task of state.tasks) {
    $("#task").append(new Option(`Task ${task.number}: target ${task.target.join(", ")} mm`, task.number));
    const label = document.createElement("label");
    label.className = "check";
    const box = element("input", { type: "checkbox", name: "task", value: task.number });
    box.checked = true;
    label.append(box, ` ${task.number}`);
    $("#study-tasks").append(label);
  }
  $("#task").value = "3";
  showTask();
}

async function loadRobot() {
  // Only the latest request counts: an older answer arriving late is dropped.
  const asked = ++state.robotRequests;
  const answer = await api("/api/robot", robotFields());
  if (asked !== state.robotRequests) return;
  clearErrors("robot");
  if (!answer.ok) {
    showError("robot", answer);
    $("#frames").replaceChildren(...(answer.data.candidates || []).map((name) => new Option(name)));
    $("#robot-summary").textContent = "";
    state.robot = null;
    return;
  }
  const robot = (state.robot = answer.data);
  const frames = $("#frames");
  frames.replaceChildren(...robot.frames.map((name) => new Option(name)));
  const chain = robot.joints.filter((j) => j.chain);
  const joints = robot.joints
    .map((j) => `${j.name} ${fmt(j.default, 1)} ${j.unit}`)
    .join(", ");
  $("#robot-summary").textContent =
    `${robot.name}: ${robot.joints.length} actuated joints (${chain.length} on the effector chain), ` +
    `${robot.base ? "a planar base" : "no base"}; effector frame ${robot.ee_frame}; ` +
    `default start: ${joints}.`;
  $('#solve-form [name="base"]').disabled = !robot.base;
  // The paper's tasks are RobuTER/ULM's: another robot starts from its own default start.
  if (!robot.paper && $("#task").value) {
    $("#task").value = "";
    state.taskCleared = true;
  } else if (robot.paper && state.taskCleared) {
    $("#task").value = "3";
    state.taskCleared = false;
  }
  showTask();
  showScene();
}

// --- the scene: a file, boxes added on the page, the margin -------------------------

function addBox(values = {}) {
  const row = document.createElement("div");
  row.className = "row box";
  const number = $$("#boxes .box").length + 1;
  const fields = [
    ["name", "Name", values.name ?? `box ${number}`, 8],
    ["size", "Size X Y Z [mm]", values.size ?? "400 400 40", 12],
    ["position", "Centre X Y Z [mm]", values.position ?? "600 0 300", 12],
    ["rpy", "Roll pitch yaw [deg]", values.rpy ?? "0 0 0", 10],
  ];
  for (const [name, text, value, size] of fields) {
    const label = document.createElement("label");
    label.textContent = `${text} `;
    const input = document.createElement("input");
    Object.assign(input, { name: `box_${name}`, value, size });
    input.addEventListener("change", showScene);
    label.append(input);
    row.append(label);
  }
  const remove = document.createElement("button");
  Object.assign(remove, { type: "button", textContent: "Remove", className: "remove-box" });
  remove.addEventListener("click", () => {
    row.remove();
    showScene();
  });
  row.append(remove);
  $("#boxes").append(row);
  showScene();
}

// The page's boxes as a scene's tables ({"box": [{name, size, position, rpy}]}), their
// numbers as JSON numbers; null for none.
function obstacles() {
  const boxes = $$("#boxes .box").map((row) => {
    const value = (name) => $(`[name="box_${name}"]`, row).value;
    const box = {};
    const name = value("name").trim();
    if (name) box.name = name;
    for (const key of ["size", "position", "rpy"]) box[key] = numbersOrText(value(key));
    return box;
  });
  return boxes.length ? { box: boxes } : null;
}

function sceneFields() {
  const form = $("#solve-form");
  const fields = {};
  const file = form.scene.value.trim();
  const boxes = obstacles();
  if (file) fields.scene = file;
  if (boxes) fields.obstacles = boxes;
  if (file || boxes) {
    fields.margin = numberOrText(form.margin.value);
    fields.self_collision = form.self_collision.checked;
    const srdf = form.srdf.value.trim();
    if (srdf) fields.srdf = srdf;
  }
  return fields;
}

function showScene() {
  if (!state.robot) return;
  const form = $("#solve-form");
  const query = new URLSearchParams({ ...robotFields(), mobile_base: String($("#mobile-base").checked) });
  // The boxes go as their JSON text, the rest as text (the server reads both).
  for (const [key, value] of Object.entries(sceneFields())) {
    query.set(key, typeof value === "object" ? JSON.stringify(value) : String(value));
  }
  const config = form.config.value.trim() || taskValue("configuration");
  const base = form.base.value.trim() || taskValue("base");
  if (config) query.set("config", config);
  if (base && state.robot.base) query.set("base", base);
  $("#scene").src = `/api/scene.html?${query}`;
}

function taskValue(key) {
  const task = state.tasks.find((t) => String(t.number) === $("#task").value);
  return task ? task[key].join(" ") : "";
}

function showTask() {
  const form = $("#solve-form");
  form.target.placeholder = taskValue("target") || "x y z";
  form.config.placeholder = taskValue("configuration") || (state.robot ? state.robot.joints.map((j) => fmt(j.default, 1)).join(" ") : "default start");
  form.base.placeholder = taskValue("base") || "0 0 0";
}

// --- solving ----------------------------------------------------------------------

// The footsteps as the API's object: the policy and, for a policy that takes them, the
// steps J [deg] T [mm] R [deg] as numbers; steps that are not three numbers go as typed,
// after the policy, for the server to name them.
function footstepsField(form) {
  const policy = form.policy.value;
  if (policy === "exact") return { policy };
  const steps = numbersOrText(form.steps.value);
  if (Array.isArray(steps) && steps.length === 3) {
    const [joint, translation, rotation] = steps;
    return { policy, joint, translation, rotation };
  }
  const typed = form.steps.value.trim();
  return policy === "fixed" ? typed : `${policy} ${typed}`;
}

function solveFields() {
  const form = $("#solve-form");
  const fields = robotFields();
  if (form.task.value) fields.task = Number(form.task.value);
  for (const name of ["target", "rpy", "quat", "config", "base"]) {
    const text = form[name].value.trim();
    if (text && !form[name].disabled) fields[name] = numbersOrText(text);
  }
  const broken = form.broken.value.trim();
  if (broken) fields.broken = broken;
  fields.footsteps = footstepsField(form);
  for (const name of ["epsilon", "max_iterations", "seed"]) fields[name] = numberOrText(form[name].value);
  if (fields.rpy !== undefined || fields.quat !== undefined) fields.epsilon_rot = numberOrText(form.epsilon_rot.value);
  for (const name of ["restarts", "pose_weight"]) {
    if (form[name].value.trim()) fields[name] = numberOrText(form[name].value);
  }
  if (form.free_axis.value) fields.free_axis = form.free_axis.value;
  return { ...fields, ...sceneFields() };
}

async function runSolve(event) {
  event.preventDefault();
  if (state.solving) return;
  clearErrors("solve");
  clearErrors("robot");
  state.solving = true;
  $("#run").disabled = true;
  $("#cancel").disabled = false;
  $("#solve-progress").textContent = "solving...";
  const poll = setInterval(pollSolve, 300);
  try {
    const answer = await api("/api/solve", solveFields());
    if (!answer.ok) {
      showError("solve", answer);
      $("#solve-progress").textContent = "";
      if (answer.headers.get("X-Error-Field") === "start") showScene(); // the bodies at fault, red
      return;
    }
    const run = answer.headers.get("X-Run");
    const details = (await api(`/api/runs/${run}`)).data;
    showResult(answer.data, details, run);
    $("#clearance-panel").hidden = !details.scene;
    if (details.scene) $("#clearance").src = `/api/runs/${run}/clearance.svg`;
    plot(details.f_obj_history_mm, answer.data.epsilon_mm, details.agents_of_steps, details.orientation_history_deg, answer.data.epsilon_rot_deg);
    // The motion is timed once the animation has loaded: the two would share the server.
    state.run = run;
    $("#scene").addEventListener("load", () => showMotion(run), { once: true });
    $("#scene").src = `/api/runs/${run}/animation.html`;
    $("#solve-progress").textContent = `done: ${details.status_text}`;
  } finally {
    clearInterval(poll);
    state.solving = false;
    $("#run").disabled = false;
    $("#cancel").disabled = true;
  }
}

// A reachable target for the loaded robot: FK of a random configuration, with its orientation.
async function sampleTarget() {
  if (!state.robot) return;
  const answer = await api("/api/sample", { ...robotFields(), seed: state.samples++ });
  clearErrors("solve");
  if (!answer.ok) {
    showError("solve", answer);
    return;
  }
  const form = $("#solve-form");
  form.target.value = answer.data.target_mm.map((v) => fmt(v, 3)).join(" ");
  form.rpy.value = answer.data.rpy_deg.map((v) => fmt(v, 3)).join(" ");
  form.quat.value = "";
  $("#task").value = "";
  showTask();
  $("#sample-note").textContent = `FK of ${answer.data.configuration.map((v) => fmt(v, 1)).join(" ")}`;
}

async function pollSolve() {
  const { data } = await api("/api/progress");
  if (state.solving && data.kind === "solve" && data.iterations !== undefined) {
    $("#solve-progress").textContent = `solving: ${data.iterations} iterations, f_Obj ${fmt(data.f_obj_mm, 3)} mm`;
  }
}

async function cancel() {
  await api("/api/cancel", {});
}

function fmt(value, digits) {
  return value === null || value === undefined ? "-" : Number(value).toFixed(digits);
}

function showResult(summary, details, run) {
  const rows = [
    ["Status", `${summary.status} (${details.status_text})`],
    ["f_Obj", `${fmt(summary.f_obj_init_mm, 3)} mm → ${fmt(summary.f_obj_mm, 3)} mm (ε ${summary.epsilon_mm} mm)`],
    ["Iterations", `${summary.iterations} accepted moves in ${details.rounds} rounds` + (summary.restarts ? `, ${summary.restarts} restarts` : "")],
    ["Moves per agent", Object.entries(summary.moves).map(([a, n]) => `${a} ${n}`).join(", ") || "none"],
    ["Failed agents", summary.failed.map((f) => `${f.agent} (round ${f.round}: ${f.reason})`).join("; ") || "none"],
    ["Broken agents", summary.broken.join(", ") || "none"],
    ["Effector", summary.effector_mm.map((v) => fmt(v, 3)).join(", ") + " mm"],
    ...(summary.orientation_error_deg === undefined ? [] : [
      ["Orientation error", `${fmt(summary.orientation_error_init_deg, 3)} deg → ${fmt(summary.orientation_error_deg, 3)} deg (ε ${summary.epsilon_rot_deg} deg)`],
      ["Effector rpy", summary.effector_rpy_deg.map((v) => fmt(v, 3)).join(", ") + " deg"],
      ["Target rpy", summary.target_orientation.rpy_deg.map((v) => fmt(v, 3)).join(", ") + " deg"],
    ]),
    ["Base", summary.base ? `x ${fmt(summary.base.x_mm, 3)} mm, y ${fmt(summary.base.y_mm, 3)} mm, θ ${fmt(summary.base.theta_deg, 3)} deg` : "no base"],
    ["Configuration", summary.configuration.map((j) => `${j.joint} ${fmt(j.value, 3)} ${j.unit}`).join(", ")],
    ["Workspace heights", `${fmt(summary.z_range_mm[0], 1)} to ${fmt(summary.z_range_mm[1], 1)} mm`],
    ...(details.scene ? [["Least clearance", `${fmt(details.min_distance_mm, 2)} mm to the scene along the path (margin ${details.margin_mm} mm)`]] : []),
    ["Wall time", `${fmt(summary.wall_time_s, 3)} s`],
  ];
  for (const warning of details.warnings) rows.push(["Warning", warning]);
  const table = $("#result-table");
  table.replaceChildren(
    ...rows.map(([name, value]) => {
      const row = document.createElement("tr");
      row.dataset.row = name;
      const head = document.createElement("th");
      head.textContent = name;
      const cell = document.createElement("td");
      cell.textContent = value;
      row.append(head, cell);
      return row;
    }),
  );
  const links = [
    [`/api/runs/${run}/solution.json`, "Solution (JSON)"],
    [`/api/runs/${run}/animation.html?download=1`, "animation (HTML)"],
    [`/api/runs/${run}/trajectory.json`, "trajectory (JSON, timed)"],
  ];
  if (details.trace) {
    links.push([`/api/runs/${run}/trace.jsonl`, "trace (JSON lines)"]);
    links.push([`/api/runs/${run}/figure4.png?download=1`, "Figure 4 (PNG)"]);
  }
  $("#downloads").replaceChildren(
    "Download: ",
    ...links.flatMap(([href, text], i) => {
      const a = document.createElement("a");
      a.href = href;
      a.textContent = text;
      a.download = "";
      return i ? [", ", a] : [a];
    }),
  );
  const messages = $("#messages");
  messages.hidden = !details.trace || summary.iterations === 0;
  messages.open = false;
  messages.dataset.src = `/api/runs/${run}/figure4.png`;
  $("#figure4").removeAttribute("src");
  $("#result").hidden = false;
}

const PALETTE = ["#1060ff", "#e8710a", "#1e8e3e", "#d93025", "#9334e6", "#12b5cb", "#b06000", "#5f6368"];

// f_Obj [mm] against the iterations, on a log axis, with epsilon dashed; under it, which
// agent's move was accepted at each iteration.
function plot(history, epsilon, agents, orientation = [], epsilonRot = null) {
  const width = 640, height = 260, left = 64, right = 16, top = 12, bottom = 40;
  const positive = history.map((v) => Math.max(v, 1e-6));
  const turned = orientation.map((v) => Math.max(v, 1e-6));
  const both = [...positive, ...turned, epsilon, ...(turned.length ? [epsilonRot] : [])];
  const low = Math.floor(Math.log10(Math.min(...both)));
  const high = Math.ceil(Math.log10(Math.max(...both)));
  const span = Math.max(high - low, 1);
  const last = Math.max(history.length - 1, 1);
  const x = (i) => left + (i / last) * (width - left - right);
  const y = (v) => top + ((high - Math.log10(Math.max(v, 1e-6))) / span) * (height - top - bottom);
  const step = Math.max(1, Math.floor(history.length / 2000));
  const end = history.length - 1;
  const polyline = (values, cls) => {
    const points = [];
    for (let i = 0; i < values.length; i += step) points.push(`${x(i).toFixed(1)},${y(values[i]).toFixed(1)}`);
    if (values.length && end % step) points.push(`${x(end).toFixed(1)},${y(values[end]).toFixed(1)}`);
    return svg("polyline", { class: cls, points: points.join(" ") });
  };
  const label = (attrs, text) => svg("text", attrs, text);
  const chart = svg("svg", { id: "fobj-plot", viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": "f_Obj over the iterations" });
  for (let k = low; k <= high; k++) {
    chart.append(
      svg("line", { class: "grid", x1: left, x2: width - right, y1: y(10 ** k), y2: y(10 ** k) }),
      label({ class: "tick", x: left - 6, y: y(10 ** k) + 4, "text-anchor": "end" }, 10 ** k >= 1 ? 10 ** k : (10 ** k).toPrecision(1)),
    );
  }
  for (const i of [0, Math.round(last / 2), last]) {
    chart.append(label({ class: "tick", x: x(i), y: height - bottom + 16, "text-anchor": "middle" }, i));
  }
  chart.append(
    svg("line", { class: "epsilon", x1: left, x2: width - right, y1: y(epsilon), y2: y(epsilon) }),
    label({ class: "tick", x: width - right, y: y(epsilon) - 4, "text-anchor": "end" }, `ε = ${epsilon} mm`),
    polyline(positive, "fobj"),
  );
  if (turned.length) {
    chart.append(
      svg("line", { class: "epsilon rot", x1: left, x2: width - right, y1: y(epsilonRot), y2: y(epsilonRot) }),
      label({ class: "tick", x: left + 4, y: y(epsilonRot) - 4 }, `ε_rot = ${epsilonRot} deg`),
      polyline(turned, "orientation"),
    );
  }
  chart.append(
    label({ class: "axis", x: (left + width - right) / 2, y: height - 6, "text-anchor": "middle" }, "iteration (accepted moves)"),
    label(
      { class: "axis", transform: `translate(14 ${(top + height - bottom) / 2}) rotate(-90)`, "text-anchor": "middle" },
      `${turned.length ? "f_Obj [mm], orientation error [deg]" : "f_Obj [mm]"}, log scale`,
    ),
  );
  const names = [...new Set(agents)];
  const colour = (name) => PALETTE[names.indexOf(name) % PALETTE.length];
  const strip = svg("svg", { id: "agent-strip", viewBox: `0 0 ${width} 10`, "aria-label": "the agent whose move was accepted, by iteration" });
  const columns = Math.min(agents.length, 600);
  for (let c = 0; c < columns; c++) {
    const i = Math.floor((c * agents.length) / columns);
    const x0 = x(i), x1 = x(Math.floor(((c + 1) * agents.length) / columns));
    strip.append(svg("rect", { x: x0.toFixed(1), y: 0, width: Math.max(x1 - x0, 0.6).toFixed(1), height: 10, fill: colour(agents[i]) }));
  }
  // Agent names come from the robot's URDF: text nodes only, never markup.
  const entry = (text, swatchClass, background) => {
    const swatch = element("span", { class: `swatch${swatchClass ? ` ${swatchClass}` : ""}` });
    if (background) swatch.style.background = background;
    const span = element("span", { class: "agent" });
    span.append(swatch, text);
    return span;
  };
  const legend = element("p", { class: "legend" });
  if (turned.length) legend.append(entry("f_Obj [mm]", "fobj"), entry("orientation error [deg]", "orientation"), " · ");
  legend.append("Accepted moves by agent: ");
  if (names.length) legend.append(...names.map((name) => entry(name, "", colour(name))));
  else legend.append("none");
  $("#plot").replaceChildren(chart, strip, legend);
}

// The solve timed (the server's mmagents.motion.timed): each joint's position and velocity
// over time, two charts sharing the time axis. Joint names come from the URDF: text only.
async function showMotion(run) {
  const panel = $("#motion-panel");
  if (run !== state.run) return; // a later solve's page: its own motion comes
  const answer = await api(`/api/runs/${run}/motion`);
  if (run !== state.run) return;
  if (!answer.ok) {
    panel.hidden = true;
    return;
  }
  const data = answer.data;
  panel.hidden = false;
  $("#motion-note").textContent =
    `${fmt(data.duration_s, 2)} s over ${data.segments} segments (the agents' own path: ` +
    `${fmt(data.unsmoothed_duration_s, 2)} s); velocities within the URDF's limits, ` +
    "accelerations within 2 rad/s² (the defaults of solve-target --trajectory).";
  const charts = [
    ["positions", "position [rad or m]", "motion-positions"],
    ["velocities", "velocity [rad/s or m/s]", "motion-velocities"],
  ].map(([key, title, id]) => lines(data.times_s, data[key], data.joint_names, title, id));
  const legend = element("p", { class: "legend" });
  data.joint_names.forEach((name, j) => {
    const swatch = element("span", { class: "swatch" });
    swatch.style.background = PALETTE[j % PALETTE.length];
    const span = element("span", { class: "agent" });
    span.append(swatch, name);
    legend.append(span);
  });
  $("#motion-plot").replaceChildren(...charts, legend);
}

// One chart: a line per coordinate (columns of `rows`) against `times` [s].
function lines(times, rows, names, title, id) {
  const width = 640, height = 200, left = 64, right = 16, top = 12, bottom = 36;
  const values = rows.flat();
  let low = Math.min(...values), high = Math.max(...values);
  if (!(high > low)) { low -= 1; high += 1; }
  const end = times[times.length - 1] || 1;
  const x = (t) => left + (t / end) * (width - left - right);
  const y = (v) => top + ((high - v) / (high - low)) * (height - top - bottom);
  const chart = svg("svg", { id, viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": `${title} over time` });
  chart.append(
    svg("line", { class: "grid", x1: left, x2: width - right, y1: y(0), y2: y(0) }),
    svg("text", { class: "tick", x: left - 6, y: y(high) + 4, "text-anchor": "end" }, fmt(high, 2)),
    svg("text", { class: "tick", x: left - 6, y: y(low) + 4, "text-anchor": "end" }, fmt(low, 2)),
    svg("text", { class: "tick", x: x(end), y: height - bottom + 16, "text-anchor": "end" }, `${fmt(end, 2)} s`),
    svg("text", { class: "axis", x: (left + width - right) / 2, y: height - 4, "text-anchor": "middle" }, `${title}, time [s]`),
  );
  names.forEach((_, j) => {
    const points = times.map((t, i) => `${x(t).toFixed(1)},${y(rows[i][j]).toFixed(1)}`).join(" ");
    chart.append(svg("polyline", { points, fill: "none", stroke: PALETTE[j % PALETTE.length], "stroke-width": 1.5 }));
  });
  return chart;
}

// --- the study --------------------------------------------------------------------

function studyFields() {
  const form = $("#study-form");
  const fields = robotFields();
  fields.footsteps = form.footsteps.value.trim();
  fields.tasks = $$('input[name="task"]:checked', form).map((e) => e.value);
  fields.cases = $$('input[name="case"]:checked', form).map((e) => e.value);
  if (!fields.tasks.length) delete fields.tasks;
  if (!fields.cases.length) delete fields.cases;
  for (const name of ["epsilon", "max_iterations", "workers"]) fields[name] = numberOrText(form[name].value);
  return fields;
}

async function runStudy(event) {
  event.preventDefault();
  clearErrors("study");
  clearErrors("robot");
  const answer = await api("/api/study", studyFields());
  if (!answer.ok) {
    showError("study", answer);
    return;
  }
  state.study = answer.data.id;
  $("#run-study").disabled = true;
  $("#cancel-study").disabled = false;
  $("#study-results").hidden = true;
  const bar = $("#study-progress");
  bar.hidden = false;
  bar.max = answer.data.total;
  bar.value = 0;
  const started = performance.now();
  while (true) {
    await new Promise((resolve) => setTimeout(resolve, 400));
    const info = (await api(`/api/studies/${state.study}`)).data;
    bar.value = info.done;
    const rate = info.done / ((performance.now() - started) / 1000);
    $("#study-status").textContent = `${info.done} / ${info.total} cells (${rate.toFixed(1)} cells/s)`;
    if (info.state === "running") continue;
    $("#run-study").disabled = false;
    $("#cancel-study").disabled = true;
    if (info.state === "done") showStudy(info);
    else if (info.state === "cancelled") $("#study-status").textContent = `cancelled after ${info.done} / ${info.total} cells`;
    else $('.error.general[data-form="study"]').textContent = info.error;
    return;
  }
}

// The study's tables (the server's Markdown rendered with its HTML escaped) rebuilt as DOM
// nodes: only these elements and a cell's alignment are kept, every text is a text node.
const MARKUP = new Set(["H1", "H2", "H3", "H4", "P", "TABLE", "THEAD", "TBODY", "TR", "TH", "TD", "STRONG", "EM", "CODE", "UL", "OL", "LI", "BR"]);

function markupNodes(html) {
  const parsed = new DOMParser().parseFromString(html, "text/html");
  const copy = (node) => {
    if (node.nodeType === Node.TEXT_NODE) return [document.createTextNode(node.textContent)];
    if (node.nodeType !== Node.ELEMENT_NODE) return [];
    const children = [...node.childNodes].flatMap(copy);
    if (!MARKUP.has(node.tagName)) return children;
    const made = document.createElement(node.tagName.toLowerCase());
    const align = node.style.textAlign;
    if (["left", "right", "center"].includes(align)) made.style.textAlign = align;
    made.append(...children);
    return [made];
  };
  return [...parsed.body.childNodes].flatMap(copy);
}

function showStudy(info) {
  const base = `/api/studies/${state.study}`;
  $("#study-status").textContent =
    `done: ${info.total} cells; selected {${info.selected.join(", ")}} (the paper selects {1, 5, 1})`;
  $("#study-tables").replaceChildren(...markupNodes(info.tables_html));
  $("#study-figures").replaceChildren(
    ...info.figures.map((name) => {
      const img = document.createElement("img");
      img.src = `${base}/${name}`;
      img.alt = name;
      return img;
    }),
  );
  const links = [["results.csv", "results (CSV)"], ["tables.md", "tables (Markdown)"], ...info.figures.map((n) => [n, n])];
  $("#study-downloads").replaceChildren(
    "Download: ",
    ...links.flatMap(([name, text], i) => {
      const a = document.createElement("a");
      a.href = `${base}/${name}?download=1`;
      a.textContent = text;
      a.download = name;
      return i ? [", ", a] : [a];
    }),
  );
  $("#study-results").hidden = false;
}

// --- wiring -----------------------------------------------------------------------

function selectTab(name) {
  for (const tab of ["solve", "study"]) {
    $(`#tab-${tab}`).setAttribute("aria-selected", String(tab === name));
    $(`#${tab}-tab`).hidden = tab !== name;
  }
}

window.addEventListener("DOMContentLoaded", async () => {
  $("#tab-solve").addEventListener("click", () => selectTab("solve"));
  $("#messages").addEventListener("toggle", (event) => {
    if (event.target.open && !$("#figure4").src) $("#figure4").src = event.target.dataset.src;
  });
  $("#tab-study").addEventListener("click", () => selectTab("study"));
  $("#solve-form").addEventListener("submit", runSolve);
  $("#study-form").addEventListener("submit", runStudy);
  $("#cancel").addEventListener("click", cancel);
  $("#cancel-study").addEventListener("click", cancel);
  $("#load-robot").addEventListener("click", loadRobot);
  $("#sample").addEventListener("click", sampleTarget);
  $("#robot-choice").addEventListener("change", () => {
    $("#robot-path").value = "";
    $("#ee-frame").value = "";
    loadRobot();
  });
  $("#mobile-base").addEventListener("change", loadRobot);
  $("#robot-path").addEventListener("change", loadRobot);
  $("#ee-frame").addEventListener("change", loadRobot);
  const form = $("#solve-form");
  form.policy.addEventListener("change", () => {
    form.steps.disabled = form.policy.value === "exact";
  });
  $("#task").addEventListener("change", () => {
    showTask();
    showScene();
  });
  $("#add-box").addEventListener("click", () => addBox());
  for (const name of ["scene", "margin", "srdf", "self_collision", "config", "base"]) form[name].addEventListener("change", showScene);
  await loadRobots();
  await loadLimits();
  await loadRobot();
  document.body.dataset.ready = "true";
});
