// vrr view: the page. Every image is one GET /api/image of the controls' values; a newer
// request (a click, a control) aborts the older ones here and the server drops them too.
"use strict";

const $ = (id) => document.getElementById(id);
// both eyes' fieldsets hold the same controls, written once in the page's <template>
for (const id of ["eyeA", "eyeB"]) $(id).append($("eye-controls").content.cloneNode(true));
const state = {
  info: null,
  client: Math.random().toString(36).slice(2) + Date.now().toString(36),
  request: 0,
  focus: Infinity,      // metres the eye tries to focus at
  compare: false,
  divider: 0.5,         // share of the width left of the divider (eye A)
  controllers: {},      // slot -> AbortController of its request in flight
  urls: {},             // slot -> object URL shown
  since: 0,             // performance.now() of the event that asked for the images
  polling: null,
  psfBusy: false,
  psfNext: null,
};
// read by the browser tests and the latency bench: one entry per image shown
window.vrr = { timings: [], state, ready: false, errors: [] };

class Stale extends Error {}

function slotBox(slot) {
  const box = $(slot === "a" ? "eyeA" : "eyeB");
  return {
    box, select: box.querySelector(".eye-select"), file: box.querySelector(".eye-file"),
    pupil: box.querySelector(".pupil"), pupilValue: box.querySelector(".pupil-value"),
    chromatic: box.querySelector(".chromatic"), description: box.querySelector(".eye-description"),
  };
}

function focusText() {
  return Number.isFinite(state.focus) ? String(state.focus) : "inf";
}

function query(slot, extra) {
  const el = slotBox(slot);
  const params = new URLSearchParams({
    eye: el.select.value, pupil: el.pupil.value, focus: focusText(),
    compositing: $("compositing").value, exposure: $("exposure").value,
    client: state.client, slot,
  });
  if (el.chromatic.value) params.set("chromatic", el.chromatic.value);
  for (const [key, value] of Object.entries(extra || {})) params.set(key, value);
  return params.toString();
}

function showMessage(text) {
  const box = $("message");
  box.textContent = text;
  box.hidden = !text;
  if (text) window.vrr.errors.push(text);
}

async function jsonError(response) {
  try {
    const body = await response.json();
    return body.error || response.statusText;
  } catch (e) {
    return `${response.status} ${response.statusText}`;
  }
}

function choice(key) {
  return state.info.eyes.find((e) => e.key === key);
}

function eyeChanged(slot, keepPupil) {
  const el = slotBox(slot);
  const eye = choice(el.select.value);
  if (!eye) return;
  el.pupil.max = eye.measured_pupil_mm;
  if (!keepPupil) el.pupil.value = eye.pupil_mm;
  if (Number(el.pupil.value) > eye.measured_pupil_mm) el.pupil.value = eye.measured_pupil_mm;
  el.pupilValue.textContent = Number(el.pupil.value).toFixed(1);
  el.description.textContent = eye.description;
  $(slot === "a" ? "labelA" : "labelB").textContent =
    `${slot.toUpperCase()}: ${eye.label}, ${Number(el.pupil.value).toFixed(1)} mm`;
}

function addEyeOption(eye) {
  for (const slot of ["a", "b"]) {
    const select = slotBox(slot).select;
    if ([...select.options].some((o) => o.value === eye.key)) continue;
    select.add(new Option(eye.label, eye.key));
  }
}

// ------------------------------------------------------------------ images
async function render() {
  const number = ++state.request;
  const since = state.since || performance.now();
  state.since = 0;
  const slots = state.compare ? ["a", "b"] : ["a"];
  for (const slot of Object.keys(state.controllers)) state.controllers[slot].abort();
  state.controllers = {};
  for (const slot of slots) state.controllers[slot] = new AbortController();
  updateDownloads();
  startPolling();
  try {
    for (const quality of ["preview", "full"]) {
      await Promise.all(slots.map((slot) => fetchImage(slot, quality, number, since)));
    }
    if (number === state.request) {
      stopPolling();
      const shown = window.vrr.timings.filter((t) => t.request === number &&
                                                      t.quality === "full");
      $("status").textContent = "shown: " + shown.map((t) =>
        `${t.what} (${t.slot.toUpperCase()}: ${(t.ms / 1000).toFixed(2)} s since asked, ` +
        `server ${t.server_s.toFixed(2)} s)${t.clipped}`).join("; ");
    }
  } catch (e) {
    if (e instanceof Stale || e.name === "AbortError") return;
    if (number === state.request) {
      stopPolling();
      $("status").textContent = "failed";
      showMessage(e.message);
    }
  }
}

async function fetchImage(slot, quality, number, since) {
  const controller = state.controllers[slot];
  if (!controller) throw new Stale();
  const asked = performance.now();
  const response = await fetch(`/api/image?${query(slot, { quality, request: number })}`,
                               { signal: controller.signal });
  if (response.status === 409) throw new Stale();
  if (!response.ok) throw new Error(await jsonError(response));
  const blob = await response.blob();
  const received = performance.now();
  if (number !== state.request) throw new Stale();
  const url = URL.createObjectURL(blob);
  const img = $(slot === "a" ? "imgA" : "imgB");
  img.src = url;
  await img.decode();
  if (number !== state.request) throw new Stale();
  if (state.urls[slot]) URL.revokeObjectURL(state.urls[slot]);
  state.urls[slot] = url;
  img.dataset.quality = quality;
  img.dataset.request = String(number);
  const clipped = Number(response.headers.get("X-VRR-Clipped") || 0);
  const entry = {
    slot, quality, request: number, ms: performance.now() - since,
    asked_ms: asked - since, received_ms: received - since,
    server_s: Number(response.headers.get("X-VRR-Seconds") || 0),
    what: response.headers.get("X-VRR-What") || "",
    clipped: clipped > 0 ? `; ${(100 * clipped).toFixed(1)}% of pixels above white, clipped` : "",
  };
  window.vrr.timings.push(entry);
  img.dispatchEvent(new CustomEvent("vrr-shown", { detail: entry }));
}

function startPolling() {
  // a preview is usually shown before the first poll would be answered: poll from 250 ms
  if (state.polling) return;
  state.polling = setTimeout(() => {
    if (state.polling) state.polling = setInterval(poll, 150);
  }, 250);
  $("status").textContent = "computing…";
}

async function poll() {
  const response = await fetch(`/api/progress?client=${state.client}`);
  if (!response.ok || !state.polling) return;
  const items = (await response.json()).filter((t) => t.request === state.request &&
                                                      t.stage !== "done");
  if (!items.length) return;
  $("status").textContent = items.map((t) => {
    const count = t.total ? ` ${t.done}/${t.total}` : (t.done ? ` ${t.done}` : "");
    return `computing ${t.slot.toUpperCase()}: ${t.what} — ${t.stage}${count}`;
  }).join("; ");
}

function stopPolling() {
  clearTimeout(state.polling);
  clearInterval(state.polling);
  state.polling = null;
}

function updateDownloads() {
  $("downloadPng").href = `/api/download?${query("a", { format: "png" })}`;
  $("downloadExr").href = `/api/download?${query("a", { format: "exr" })}`;
}

// ------------------------------------------------------------------ focus and PSF
function pixelOf(event) {
  const rect = $("view").getBoundingClientRect();
  const x = Math.floor((event.clientX - rect.left) / rect.width * state.info.width);
  const y = Math.floor((event.clientY - rect.top) / rect.height * state.info.height);
  return [Math.min(Math.max(x, 0), state.info.width - 1),
          Math.min(Math.max(y, 0), state.info.height - 1)];
}

function focusAt(x, y) {
  // the depth map is on the page: the images are asked for at once, the report alongside
  const depth = state.depth[y * state.info.width + x];
  state.focus = Number.isFinite(depth) ? depth : Infinity;
  const distance = Number.isFinite(state.focus) ? `${state.focus.toPrecision(3)} m` : "infinity";
  $("focus").textContent = `clicked pixel (${x}, ${y}) at ${distance}`;
  $("targets").value = "";
  render();
  reportFocus(x, y, distance);
}

async function reportFocus(x, y, distance) {
  const lines = [];
  for (const slot of state.compare ? ["a", "b"] : ["a"]) {
    const response = await fetch(`/api/focus?${query(slot, { x, y })}`);
    if (!response.ok) {
      showMessage(await jsonError(response));
      return;
    }
    lines.push(`${slot.toUpperCase()}: ${(await response.json()).text}`);
  }
  $("focus").textContent = `clicked pixel (${x}, ${y}) at ${distance} — ${lines.join("; ")}`;
}

async function showPsf(x, y) {
  if (state.psfBusy) {
    state.psfNext = [x, y];
    return;
  }
  state.psfBusy = true;
  try {
    const response = await fetch(`/api/psf?${query("a", { x, y })}`);
    if (response.ok) {
      const facts = JSON.parse(response.headers.get("X-VRR-PSF"));
      const url = URL.createObjectURL(await response.blob());
      const old = $("psf").src;
      $("psf").src = url;
      if (old.startsWith("blob:")) URL.revokeObjectURL(old);
      const at = facts.distance_m === null ? "infinity" : `${facts.distance_m.toPrecision(3)} m`;
      $("psfcaption").textContent = `PSF of eye A at the cursor's depth (${at}): defocus ` +
        `${facts.defocus_dpt.toFixed(2)} D, ${facts.size_px} px across at ` +
        `${facts.pitch_arcmin}′/px` + (facts.binned > 1 ? `, shown binned ${facts.binned}x${facts.binned}`
                                                         : "") + ", normalised to its peak";
    }
  } finally {
    state.psfBusy = false;
    if (state.psfNext) {
      const [nx, ny] = state.psfNext;
      state.psfNext = null;
      showPsf(nx, ny);
    }
  }
}

// ------------------------------------------------------------------ divider
function applyDivider() {
  const share = `${(100 * state.divider).toFixed(2)}%`;
  $("imgB").style.clipPath = `inset(0 0 0 ${share})`;
  $("divider").style.left = share;
}

function setCompare(on) {
  state.compare = on;
  $("compare").checked = on;
  $("eyeB").disabled = !on;
  for (const id of ["imgB", "divider", "labelB"]) $(id).hidden = !on;
  applyDivider();
}

// ------------------------------------------------------------------ uploads
async function upload(slot, file) {
  showMessage("");
  if (file.size > state.info.max_upload_bytes) {
    showMessage(`eye file ${file.name} is ${file.size} bytes; at most ` +
                `${state.info.max_upload_bytes} are accepted`);
    return;
  }
  const response = await fetch(`/api/eye?filename=${encodeURIComponent(file.name)}`,
                               { method: "POST", body: file });
  if (!response.ok) {
    showMessage(`could not use eye file ${file.name}: ${await jsonError(response)}`);
    return;
  }
  const eye = await response.json();
  state.info.eyes.push(eye);
  addEyeOption(eye);
  slotBox(slot).select.value = eye.key;
  eyeChanged(slot, false);
  render();
}

// ------------------------------------------------------------------ start
async function start() {
  const response = await fetch("/api/info");
  state.info = await response.json();
  const info = state.info;
  state.depth = new Float32Array(await (await fetch("/api/depth")).arrayBuffer());
  $("source").textContent = `${info.label}, ${info.pitch_arcmin}′ per pixel — ${info.note}`;
  const zoom = Math.max(1, Math.min(4, Math.floor(720 / info.width)));
  for (const id of ["imgA", "imgB"]) {
    $(id).style.width = `${info.width * zoom}px`;
    $(id).style.height = `${info.height * zoom}px`;
  }
  $("stage").style.maxWidth = `${Math.max(info.width * zoom, 480)}px`;
  for (const eye of info.eyes) addEyeOption(eye);
  const keys = info.eyes.map((e) => e.key);
  const first = info.started[0] || (keys.includes("preset:typical-6mm") ? "preset:typical-6mm"
                                                                       : keys[0]);
  const second = info.started[1] || keys.find((k) => k !== first && k.endsWith("myope-2d")) ||
                 keys.find((k) => k !== first);
  for (const [slot, key] of [["a", first], ["b", second]]) {
    const el = slotBox(slot);
    el.chromatic.add(new Option("the eye's own", ""));
    for (const mode of info.chromatic) el.chromatic.add(new Option(mode, mode));
    el.chromatic.value = info.chromatic_start;
    el.select.value = key;
    eyeChanged(slot, false);
    el.select.addEventListener("change", () => { eyeChanged(slot, false); render(); });
    el.pupil.addEventListener("input", () => eyeChanged(slot, true));
    el.pupil.addEventListener("change", () => render());
    el.chromatic.addEventListener("change", () => render());
    el.file.addEventListener("change", () => {
      if (el.file.files.length) upload(slot, el.file.files[0]);
      el.file.value = "";
    });
  }
  for (const mode of info.compositing) $("compositing").add(new Option(mode, mode));
  $("compositing").addEventListener("change", () => render());
  $("exposure").addEventListener("input", () => {
    $("exposure-value").textContent = $("exposure").value;
  });
  $("exposure").addEventListener("change", () => render());
  for (const [name, metres] of Object.entries(info.targets)) {
    $("targets").add(new Option(`${name} (${metres.toPrecision(3)} m)`, String(metres)));
  }
  $("targets").addEventListener("change", (event) => {
    if (!$("targets").value) return;
    state.since = event.timeStamp;
    state.focus = Number($("targets").value);
    $("focus").textContent = `focus target ${$("targets").selectedOptions[0].text}`;
    render();
  });
  $("compare").addEventListener("change", () => { setCompare($("compare").checked); render(); });

  const view = $("view");
  view.addEventListener("click", (event) => {
    if (event.target.closest("#divider")) return;
    state.since = event.timeStamp;
    const [x, y] = pixelOf(event);
    focusAt(x, y);
  });
  view.addEventListener("mousemove", (event) => {
    const [x, y] = pixelOf(event);
    showPsf(x, y);
  });
  const divider = $("divider");
  divider.addEventListener("pointerdown", (event) => {
    divider.setPointerCapture(event.pointerId);
    event.preventDefault();
  });
  divider.addEventListener("pointermove", (event) => {
    if (!divider.hasPointerCapture(event.pointerId)) return;
    const rect = view.getBoundingClientRect();
    state.divider = Math.min(Math.max((event.clientX - rect.left) / rect.width, 0), 1);
    applyDivider();
  });
  divider.addEventListener("click", (event) => event.stopPropagation());
  setCompare(info.started.length > 1);
  window.vrr.ready = true;
  await render();
}

start().catch((e) => showMessage(`could not start: ${e.message}`));
