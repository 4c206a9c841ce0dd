// HERON console: plain JavaScript, no library, nothing loaded from anywhere but this server.
// State arrives by server-sent events (and with every answer to an action); the "now" line
// moves between updates from the session clock. The plan itself is re-timed by the server.
(function () {
  "use strict";
  const $ = (id) => document.getElementById(id);
  // With HERON_TOKEN set, /login puts an HttpOnly session cookie in place: the token is
  // never in the address bar, the history or the event-stream URL.
  const auth = {};
  const SVG = "http://www.w3.org/2000/svg";
  let state = null, stream = null, received = 0, dishes = [];

  // ------------------------------------------------------------------ server calls
  async function call(method, path, body) {
    const res = await fetch(path, { method, headers: { "Content-Type": "application/json", ...auth },
                                    body: body ? JSON.stringify(body) : undefined });
    const data = await res.json().catch(() => ({}));
    if (!res.ok) throw new Error(message(data, res.status));
    return data;
  }

  function message(data, status) {
    const d = data && data.detail;
    if (typeof d === "string" && d) return d;
    if (Array.isArray(d) && d.length) return d.map((e) => (e.loc ? e.loc.slice(1).join(".") + ": " : "") + e.msg).join("; ");
    return "the server answered " + status;
  }

  // ------------------------------------------------------------------ helpers
  const clock = (s) => { const w = Math.max(0, Math.round(s)); return Math.floor(w / 60) + ":" + String(w % 60).padStart(2, "0"); };
  function now() {
    if (!state) return 0;
    return state.finished ? state.results.final_makespan : state.now + (performance.now() - received) / 1000 * state.speed;
  }
  function el(name, attrs, text) {
    const node = document.createElementNS(SVG, name);
    for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, String(v));
    if (text !== undefined) node.textContent = text;
    return node;
  }
  function setButton(button, label, enabled) { button.textContent = label; button.disabled = !enabled; }

  // ------------------------------------------------------------------ start form
  async function loadScenes() {
    try {
      const scenes = await call("GET", "api/scenes");
      $("scene").replaceChildren(...scenes.map((n) => new Option(n, n, n === "FloorPlan1", n === "FloorPlan1")));
      await loadDishes();
    } catch (err) { $("start-error").textContent = err.message; }
  }

  async function loadDishes() {
    $("dish").replaceChildren(new Option("loading…", ""));
    dishes = await call("GET", "api/scenes/" + encodeURIComponent($("scene").value) + "/dishes");
    $("dish").replaceChildren(...dishes.map((d) => {
      const o = new Option(d.dish + (!d.supported ? " (not in this kitchen)" : d.standins ? " (with stand-ins)" : ""), d.dish);
      o.disabled = !d.supported;
      return o;
    }));
    const first = dishes.find((d) => d.supported && d.dish === "salad") || dishes.find((d) => d.supported);
    if (first) { $("dish").value = first.dish; suggest(first.goal); }
    dishNote();
  }

  // the goal box takes a dish's goal only while it holds no text of the person's own
  let suggested = $("goal").value;
  function suggest(goal) {
    const typed = $("goal").value.trim();
    if (!typed || typed === suggested.trim()) $("goal").value = goal;
    suggested = goal;
  }

  // what the chosen dish needs from stand-ins, and which dishes this kitchen cannot make
  function dishNote() {
    const d = dishes.find((x) => x.dish === $("dish").value);
    const missing = dishes.filter((x) => !x.supported).map((x) => x.dish);
    $("dish-note").textContent = [
      d && d.standins ? d.standins + "." : "",
      missing.length ? "Not possible in " + $("scene").value + ": " + missing.join(", ") + "." : "",
    ].filter(Boolean).join(" ");
  }

  $("scene").addEventListener("change", () => loadDishes().catch((err) => { $("start-error").textContent = err.message; }));
  $("dish").addEventListener("change", () => {
    const d = dishes.find((x) => x.dish === $("dish").value);
    if (d) { $("goal").value = d.goal; suggested = d.goal; }  // a dish chosen: its goal
    dishNote();
  });
  // the chosen dish's kitchen (its stand-ins variant where it needs one, for its own goal)
  function startScene() {
    const d = dishes.find((x) => x.dish === $("dish").value);
    return d && d.scene && $("goal").value.trim() === d.goal.trim() ? d.scene : $("scene").value;
  }
  $("start-form").addEventListener("submit", async (ev) => {
    ev.preventDefault();
    $("start-error").textContent = "";
    $("create").disabled = true;
    try { const s = await call("POST", "api/sessions", { goal: $("goal").value, scene: startScene() }); open(s.id); }
    catch (err) { $("start-error").textContent = err.message; }
    finally { $("create").disabled = false; }
  });

  // ------------------------------------------------------------------ a session
  function open(id) {
    history.replaceState(null, "", "?session=" + id);
    $("start").hidden = true; $("live").hidden = false; $("results").hidden = true;
    if (stream) stream.close();
    stream = new EventSource("api/sessions/" + id + "/stream");
    stream.addEventListener("state", (e) => update(JSON.parse(e.data)));
  }

  function update(next) {
    // an older answer (a re-timing to the clock keeps the version: then the older now is older)
    if (state && next.id === state.id && (next.version < state.version ||
        (next.version === state.version && next.now < state.now && !next.finished))) return;
    state = next; received = performance.now(); render();
  }

  function render() {
    const s = state, h = s.human, paused = Boolean(h.paused_until) && !s.finished;
    $("status").textContent = (s.finished ? "Finished: " : "Working on: ") + s.goal + " · " + s.scene;
    $("human-current").textContent = h.current || (paused ? "paused" : "–");
    $("human-next").textContent = h.next || "–";
    $("human-next").dataset.start = h.next_start == null ? "" : String(h.next_start);
    $("human-next").dataset.now = String(s.now);
    $("human-next-when").textContent = h.next && h.next_start != null ? nextWhen(h) : "";
    setButton($("btn-started"), h.next ? "I started " + h.next : "I started …", !s.finished && !h.current && h.next_ready);
    setButton($("btn-done"), h.current ? "Done with " + h.current : "Done with …", !s.finished && Boolean(h.current));
    setButton($("btn-decline"), h.next ? "Not me: " + h.next : "Not me", !s.finished && Boolean(h.next) && !paused);
    $("btn-pause").disabled = s.finished || paused;
    $("btn-resume").hidden = !paused;
    $("paused-badge").hidden = !paused;
    $("replanning-badge").hidden = !s.replanning;
    $("btn-say").disabled = s.finished;
    const robot = Object.entries(s.running).find(([a]) => a !== h.id);
    $("robot-current").textContent = robot ? robot[1].task : "–";
    renderLists(s);
    renderQuestions(s);
    renderResults(s);
    draw();
  }

  function nextWhen(h) {
    if (!h.next_ready) {
      const prefix = h.next + " waits for ";
      const why = !h.next_waits ? "after what it waits for"
        : h.next_waits.startsWith(prefix) ? "after " + h.next_waits.slice(prefix.length)
        : "when " + h.next_waits;
      return "planned at " + clock(h.next_start) + ", " + why;
    }
    return h.next_start <= now() + 1 ? "you can start it now" : "planned at " + clock(h.next_start);
  }

  function renderLists(s) {
    $("replans").replaceChildren(...s.replans.slice(1).map((r) => {
      const li = document.createElement("li");
      li.textContent = clock(r.time) + " – " + r.trigger.split("+").join(", ");
      return li;
    }));
    $("said").replaceChildren(...s.utterances.map((u) => {
      const li = document.createElement("li");
      li.textContent = "“" + u.text + "” at " + clock(u.t);
      return li;
    }));
    const recent = s.changes.slice().reverse();
    const key = recent.length ? recent[0].count + ":" + recent.length : "";
    if ($("changes").dataset.key === key) return;  // unchanged: do not make screen readers repeat it
    $("changes").dataset.key = key;
    $("changes").replaceChildren(...recent.slice(0, 4).map((c, i) => {
      const p = document.createElement("p");
      p.className = i ? "old" : "";
      p.textContent = "At " + clock(c.t) + " (" + c.trigger.split("+").join(", ") + "): " + c.lines.join("; ") + ".";
      return p;
    }));
  }

  function renderQuestions(s) {
    $("questions").replaceChildren(...(s.questions || []).map((q) => {
      const box = document.createElement("div");
      box.className = "question";
      const p = document.createElement("p");
      p.textContent = q.text;
      const drop = document.createElement("button");
      drop.type = "button"; drop.textContent = "Drop that part";
      drop.onclick = () => send({ type: "answer", task: q.task, drop: true });
      const keep = document.createElement("button");
      keep.type = "button"; keep.textContent = "I will do it after all";
      keep.onclick = () => send({ type: "answer", task: q.task, drop: false });
      const row = document.createElement("div");
      row.className = "actions"; row.append(drop, keep);
      box.append(p, row);
      return box;
    }));
  }

  function renderResults(s) {
    $("results").hidden = !s.finished;
    if (!s.finished) return;
    const r = s.results;
    $("results").dataset.success = String(r.success);
    const rows = [
      ["Goal met", r.goal_met ? "yes" : "no" + (r.unmet_conditions.length ? " (unmet: " + r.unmet_conditions.join(", ") + ")" : "")],
      ["Success", r.success ? "yes" : "no"],
      ["Time taken", clock(r.final_makespan) + " (" + r.final_makespan.toFixed(1) + " s)"],
      ["Re-plans", String(r.replanning_count)],
      ["Tasks done", String(s.done.length)],
      ["Balance (busy time)", r.balance.toFixed(2)],
    ];
    if (s.stopped) rows.push(["Stopped", s.stopped]);
    if (r.failures.length) rows.push(["Problems", r.failures.join("; ")]);
    $("results-list").replaceChildren(...rows.flatMap(([k, v]) => {
      const dt = document.createElement("dt"); dt.textContent = k;
      const dd = document.createElement("dd"); dd.textContent = v;
      return [dt, dd];
    }));
  }

  // ------------------------------------------------------------------ the Gantt chart
  function niceStep(span, ticks) {
    const raw = span / Math.max(1, ticks);
    return [5, 10, 15, 30, 60, 120, 300, 600, 900, 1800, 3600].find((s) => s >= raw) || 3600;
  }

  // An appliance's process that runs on its own (the coffee machine after it is switched
  // on) leaves its agent free: the agent's row shows the attended part only, and the
  // process goes on a row of its own for the appliance, as a thin bar, never over the
  // agent's other tasks. Each piece: { row, task, start, stop, kind, agent, process }.
  function pieces(s, entries, running) {
    const proc = s.unattended || {}, out = [], doneIds = new Set(s.done.map((d) => d.task));
    const released = Object.fromEntries((s.processes || []).map((p) => [p.task, p.released]));
    const split = (e, stop, cut, kind, processKind) => {
      out.push({ row: e.agent, task: e.task, start: e.start, stop: cut, kind, agent: e.agent, travel: e.travel });
      if (stop > cut) out.push({ row: "appliance:" + proc[e.task].appliance, task: e.task, start: cut, stop,
                                 kind: processKind, agent: e.agent, process: proc[e.task].appliance });
    };
    s.done.forEach((e) => {
      const stop = e.end || e.start;
      if (proc[e.task] && e.released != null) split(e, stop, e.released, "done", "done");
      else out.push({ row: e.agent, task: e.task, start: e.start, stop, kind: "done", agent: e.agent });
    });
    entries.filter((e) => !doneIds.has(e.task)).forEach((e) => {
      const kind = running[e.task] ? "running" : "planned";
      if (e.task in released) split(e, e.end, released[e.task] == null ? e.start : released[e.task], "done", "running");
      else if (proc[e.task]) split(e, e.end, Math.max(e.start, e.end - proc[e.task].seconds), kind, "planned");
      else out.push({ row: e.agent, task: e.task, start: e.start, stop: e.end, kind, agent: e.agent, travel: e.travel });
    });
    return out;
  }

  // The rows: each agent's, then one per appliance with a process, thinner (y: its top).
  function rows(s, parts, top, lane) {
    const ids = [...s.agents.map((a) => a.id), ...new Set(parts.filter((p) => p.process).map((p) => p.row))];
    let y = top;
    return ids.map((id) => {
      const h = id.startsWith("appliance:") ? Math.round(lane * 0.7) : lane, row = { id, y, h };
      y += h;
      return row;
    });
  }

  function rowLabel(row, s, narrow) {  // an appliance's name in words, on two lines if need be
    const size = narrow ? 11 : 13, x = 4, mid = row.y + row.h / 2;
    if (!row.id.startsWith("appliance:")) {
      return el("text", { x, y: mid + 4, "font-size": size, "font-weight": 600 }, row.id === s.human.id ? "you" : row.id);
    }
    const words = row.id.slice(10).replace(/([a-z])([A-Z])/g, "$1 $2").toLowerCase().split(" ");
    const lines = words.length > 1 ? [words[0], words.slice(1).join(" ")] : words;
    const text = el("text", { x, y: mid + 4 - (lines.length - 1) * 5.5, "font-size": size - 2, fill: "#444", class: "row-label" });
    lines.forEach((line, i) => text.append(el("tspan", { x, dy: i ? 11 : 0 }, line)));
    return text;
  }

  function draw() {
    const s = state, svg = $("gantt");
    if (!s) return;
    const W = Math.max(240, $("gantt-box").clientWidth), narrow = W < 560;
    const left = narrow ? 58 : 84, right = 12, top = 30, lane = narrow ? 40 : 46, barH = lane - 14;
    const kinds = Object.fromEntries(s.agents.map((a) => [a.id, a.kind]));
    const entries = s.finished ? [] : s.schedule.entries || [];  // once finished, show what happened
    const running = Object.fromEntries(Object.entries(s.running).map(([a, r]) => [r.task, a]));
    const parts = pieces(s, entries, running), lanes = rows(s, parts, top, lane);
    const t = now();
    const end = Math.max(10, t, ...entries.map((e) => e.end), ...s.done.map((e) => e.end || 0)) * 1.04;
    const x = (v) => left + (v / end) * (W - left - right);
    const bottom = lanes[lanes.length - 1].y + lanes[lanes.length - 1].h, H = bottom + 22;
    svg.setAttribute("viewBox", "0 0 " + W + " " + H);
    svg.setAttribute("height", String(H));
    const g = [el("title", { id: "gantt-title" }, "schedule of " + lanes.map((r) => r.id.replace("appliance:", "")).join(", ") + ", now " + clock(t))];
    const step = niceStep(end, Math.floor((W - left) / (narrow ? 60 : 80)));
    for (let v = 0; v <= end; v += step) {  // time axis
      g.push(el("line", { x1: x(v), x2: x(v), y1: top - 4, y2: bottom, stroke: "#e2e2e2" }));
      g.push(el("text", { x: x(v), y: H - 6, "font-size": 11, "text-anchor": "middle", fill: "#555", class: "tick" }, clock(v)));
    }
    // The now line goes under the bars: a task starting now (the person's next, often a
    // two-second pickup) would otherwise hide beneath it.
    const nx = x(t), anchor = nx > W - 70 ? "end" : nx < left + 40 ? "start" : "middle";
    g.push(el("line", { id: "now-line", x1: nx, x2: nx, y1: 12, y2: bottom, stroke: "var(--now)", "stroke-width": 3 }));
    lanes.forEach((row) => {
      g.push(rowLabel(row, s, narrow));
      const thin = row.id.startsWith("appliance:"), h = thin ? Math.round(barH * 0.45) : barH;
      const y = thin ? row.y + (row.h - h) / 2 : row.y + 6;
      parts.filter((p) => p.row === row.id).forEach((p) => {
        if (p.travel > 0) g.push(el("line", { class: "travel", x1: x(p.start - p.travel), x2: x(p.start), y1: y + barH / 2, y2: y + barH / 2,
                                              stroke: "#555", "stroke-width": 3, "stroke-dasharray": "2 3" }));
        g.push(...bar(p, y, h, x, kinds[p.agent], p.kind === "planned" && p.task === s.human.next && p.agent === s.human.id));
      });
    });
    replanClusters(s.replans.slice(1), x).forEach((c) => g.push(replanMarker(c, x, top, bottom)));
    g.push(el("text", { id: "now-label", x: nx + (anchor === "start" ? 4 : anchor === "end" ? -4 : 0), y: 11, "font-size": 11,
                        "font-weight": 700, "text-anchor": anchor }, "now " + clock(t)));
    svg.replaceChildren(...g);
    const rb = Object.entries(s.running).find(([a]) => a !== s.human.id);
    $("robot-progress").style.width = rb ? Math.min(100, 100 * (t - rb[1].start) / Math.max(0.1, rb[1].planned)) + "%" : "0";
  }

  // Re-plans whose label would overlap the one before share its marker ("↻3–7"): each
  // label starts at its first re-plan and the next marker starts after it, so labels never
  // overlap however many re-plans there are (a late task on a phone once made 20 in a row).
  const replanLabel = (c) => "↻" + c[0].count + (c.length > 1 ? "–" + c[c.length - 1].count : "");
  const labelWidth = (text) => 7 * text.length + 4;  // 10 px font, generous

  function replanClusters(replans, x) {
    const out = [];
    for (const r of replans) {
      const last = out[out.length - 1];
      if (last && x(r.time) < x(last[0].time) + labelWidth(replanLabel(last))) last.push(r);
      else out.push([r]);
    }
    return out;
  }

  function replanMarker(c, x, y1, y2) {
    const a = c[0], b = c[c.length - 1], xa = x(a.time), xb = x(b.time);
    const group = el("g", { class: "replan-group", "data-count": c.length });
    group.append(el("title", {}, (c.length > 1 ? "re-plans " + a.count + "–" + b.count : "re-plan " + a.count) + ": " +
      c.map((r) => clock(r.time) + " " + r.trigger.split("+").join(", ")).join("; ")));
    if (c.length > 1) group.append(el("rect", { x: xa, y: y1 - 6, width: Math.max(3, xb - xa), height: y2 - y1 + 6,
                                               fill: "var(--replan)", "fill-opacity": 0.15 }));
    for (const at of c.length > 1 ? [xa, xb] : [xa]) {
      group.append(el("line", { class: "replan", x1: at, x2: at, y1: y1 - 6, y2, stroke: "var(--replan)",
                                "stroke-width": 2, "stroke-dasharray": "5 3" }));
    }
    group.append(el("text", { x: xa, y: y1 - 9, "font-size": 10, fill: "#8a3d6b", class: "replan-label" }, replanLabel(c)));
    return group;
  }

  // Planned bars are at least 6 px wide so a short task is still seen (and tapped) on a
  // phone; the person's next task is outlined, so "Next: …" can be found on the chart.
  function bar(p, y, h, x, agentKind, next) {
    const human = agentKind === "human", { task, start, stop, kind, agent } = p;
    const w = Math.max(kind === "planned" ? 6 : 2, x(stop) - x(start)), out = [];
    const colour = human ? "var(--human)" : "var(--robot)", pale = human ? "var(--human-pale)" : "var(--robot-pale)";
    const fill = kind === "done" ? (human ? "url(#hatch-human)" : "url(#hatch-robot)") : p.process ? pale : colour;
    const rect = el("rect", { class: kind + (p.process ? " process" : "") + (next ? " next" : ""), x: x(start), y, width: w, height: h,
                              rx: 3, fill, stroke: kind === "running" || next ? "var(--now)" : colour,
                              "stroke-dasharray": p.process ? "4 2" : next ? "3 2" : "none", "stroke-width": kind === "running" || next ? 2.5 : 1, "data-task": task, "data-start": start,
                              "data-stop": stop, "data-row": p.row });
    const what = p.process ? " · " + p.process + " on its own (" + (human ? "you are" : "the " + agent + " is") + " free)" : " · " + agent;
    rect.append(el("title", {}, task + what + " · " + clock(start) + "–" + clock(stop) + (kind === "done" ? " (done)" : kind === "running" ? " (under way)" : "")));
    out.push(rect);
    const fits = Math.floor((w - 6) / 6.2);
    if (fits >= 2 && h >= 12) {
      const text = task.length > fits ? task.slice(0, fits - 1) + "…" : task;
      const label = el("text", { x: x(start) + 4, y: y + h / 2 + 4, "font-size": 11, fill: kind === "done" || p.process ? "#1d1d1d" : "#fff",
                                 "pointer-events": "none", class: "bar-label" }, text);
      out.push(label);
    }
    return out;
  }

  function patterns() {  // hatching for finished bars (distinguishable without colour)
    const defs = document.createElementNS(SVG, "svg");
    defs.setAttribute("width", "0"); defs.setAttribute("height", "0"); defs.setAttribute("aria-hidden", "true");
    defs.style.position = "absolute";
    defs.innerHTML = ["human", "robot"].map((k) =>
      `<defs><pattern id="hatch-${k}" width="6" height="6" patternUnits="userSpaceOnUse" patternTransform="rotate(45)">` +
      `<rect width="6" height="6" fill="var(--${k}-pale)"/><line x1="0" y1="0" x2="0" y2="6" stroke="#fff" stroke-width="3"/></pattern></defs>`).join("");
    document.body.append(defs);
  }

  // ------------------------------------------------------------------ actions
  async function send(body) {
    $("error").textContent = "";
    try { update(await call("POST", "api/sessions/" + state.id + "/events", body)); }
    catch (err) { $("error").textContent = err.message; }
  }

  $("btn-started").onclick = () => state && state.human.next && send({ type: "started", task: state.human.next });
  $("btn-done").onclick = () => state && state.human.current && send({ type: "done", task: state.human.current });
  $("btn-decline").onclick = () => state && state.human.next && send({ type: "decline", task: state.human.next });
  $("btn-pause").onclick = () => {
    const minutes = parseFloat($("pause-minutes").value);
    if (!(minutes > 0 && minutes <= 240)) { $("error").textContent = "pause: give minutes between 0.05 and 240"; return; }
    send({ type: "pause", minutes }).then(() => $("btn-resume").focus());
  };
  $("btn-resume").onclick = () => send({ type: "resume" }).then(() => $("btn-started").focus());
  $("say-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    const text = $("utterance").value.trim();
    if (!text) { $("error").textContent = "type an instruction first"; return; }
    send({ type: "utterance", text }).then(() => { if (!$("error").textContent) $("utterance").value = ""; });
  });
  $("btn-new").onclick = () => {
    if (stream) stream.close();
    stream = null; state = null;
    history.replaceState(null, "", location.pathname);
    $("live").hidden = true; $("start").hidden = false;
    $("goal").focus();
  };

  function tick() {
    if (!state) return;
    draw();
    const h = state.human;
    if (h.paused_until && !state.finished) {
      const left = Math.max(0, h.paused_until - now());
      $("countdown").textContent = clock(left) + " left";
    }
  }

  patterns();
  window.addEventListener("resize", () => state && draw());
  const existing = new URLSearchParams(location.search).get("session");
  loadScenes();
  if (existing) open(existing);
  setInterval(tick, 250);
})();
