// The browser half of course.canvas.GeometryCanvas: draw the display lists the kernel sends
// (course/display.py documents the items) and send pointer events back, in canvas pixels.
// It never solves, picks or projects: every pixel it draws was computed in Python.
//
// Moves are coalesced: at most one "move" is in flight; until the frame that answers it
// (ack >= its seq) arrives, newer positions replace each other, and only the latest is sent.
// Moves are read from "pointerrawupdate" where the browser has it (Chromium): "pointermove" is
// held back to the next animation frame, up to 16 ms of waiting before the kernel hears of the
// move. "pointermove" is still listened to (other browsers, synthetic events); a move whose time
// stamp is not newer than the last one handled is the same input seen twice and is skipped.
// After each frame a "course-frame" DOM event is dispatched on the widget's element, with
// {ack, eventTime, x, y, bytes}: the time stamp and position of the pointer event the frame
// answers, and the frame's JSON size (tests measure latency with it).

const LOST_MS = 1000; // a frame not answered within this is taken as lost: send the next move anyway

function applyStyle(ctx, style, width) {
  ctx.globalAlpha = style.alpha ?? 1;
  ctx.strokeStyle = style.stroke ?? "#000";
  ctx.fillStyle = style.fill ?? style.stroke ?? "#000";
  ctx.lineWidth = width > 0 ? width : style.width ?? 1;
  ctx.lineCap = style.cap ?? "butt";
  ctx.lineJoin = "round";
  ctx.setLineDash(style.dash ?? []);
  ctx.font = style.font ?? "11px sans-serif";
}

function drawItem(ctx, styles, item) {
  const kind = item[0];
  const style = styles[item[1]] ?? {};
  if (kind === "text") {
    applyStyle(ctx, style, 0);
    ctx.fillText(String(item[3]), item[2][0], item[2][1]);
    return;
  }
  if (kind === "poly" || kind === "dots") {
    applyStyle(ctx, style, 0);
    const p = item[2];
    ctx.beginPath();
    if (kind === "poly") {
      ctx.moveTo(p[0], p[1]);
      for (let i = 2; i < p.length; i += 2) ctx.lineTo(p[i], p[i + 1]);
      ctx.closePath();
    } else {
      for (let i = 0; i < p.length; i += 3) {
        ctx.moveTo(p[i] + p[i + 2], p[i + 1]);
        ctx.arc(p[i], p[i + 1], p[i + 2], 0, 2 * Math.PI);
      }
    }
    ctx.fill();
    return;
  }
  applyStyle(ctx, style, item[2]);
  const p = item[3];
  ctx.beginPath();
  if (kind === "line") {
    ctx.moveTo(p[0], p[1]);
    for (let i = 2; i < p.length; i += 2) ctx.lineTo(p[i], p[i + 1]);
  } else if (kind === "segs") {
    for (let i = 0; i + 3 < p.length; i += 4) {
      ctx.moveTo(p[i], p[i + 1]);
      ctx.lineTo(p[i + 2], p[i + 3]);
    }
  } else if (kind === "ring") {
    for (let i = 0; i < p.length; i += 3) {
      ctx.moveTo(p[i] + p[i + 2], p[i + 1]);
      ctx.arc(p[i], p[i + 1], p[i + 2], 0, 2 * Math.PI);
    }
  } else if (kind === "cross") {
    for (let i = 0; i < p.length; i += 3) {
      const [x, y, s] = [p[i], p[i + 1], p[i + 2]];
      ctx.moveTo(x - s, y - s);
      ctx.lineTo(x + s, y + s);
      ctx.moveTo(x - s, y + s);
      ctx.lineTo(x + s, y - s);
    }
  } else if (kind === "arc") {
    ctx.arc(p[0], p[1], p[2], p[3], p[4]);
  } else if (kind === "ellipse") {
    ctx.ellipse(p[0], p[1], Math.max(p[2], 0), Math.max(p[3], 0), p[4], 0, 2 * Math.PI);
  } else {
    return; // an item kind this module does not know: skip it
  }
  ctx.stroke();
}

function drawList(ctx, styles, items) {
  for (const item of items ?? []) {
    try {
      drawItem(ctx, styles, item);
    } catch (err) {
      console.warn("course canvas: could not draw", item, err);
    }
  }
  ctx.globalAlpha = 1;
}

function render({ model, el }) {
  const root = document.createElement("div");
  root.className = "course-canvas";
  const canvas = document.createElement("canvas");
  canvas.style.display = "block";
  canvas.style.touchAction = "none";
  canvas.style.cursor = "crosshair";
  canvas.style.maxWidth = "100%";
  const readout = document.createElement("div");
  readout.className = "course-readout";
  readout.style.font = "12px monospace";
  readout.style.whiteSpace = "pre-wrap";
  readout.style.minHeight = "1.4em";
  root.append(canvas, readout);
  el.append(root);

  const ctx = canvas.getContext("2d");
  const backCanvas = document.createElement("canvas"); // the background, drawn once per change
  const backCtx = backCanvas.getContext("2d");
  let background = [];
  let items = [];
  let width = 0;
  let height = 0;
  let ratio = 1;

  function resize() {
    width = model.get("width");
    height = model.get("height");
    ratio = window.devicePixelRatio || 1;
    for (const c of [canvas, backCanvas]) {
      c.width = Math.round(width * ratio);
      c.height = Math.round(height * ratio);
    }
    canvas.style.width = `${width}px`;
    canvas.style.height = `${height}px`;
  }

  function paintBackground() {
    backCtx.setTransform(1, 0, 0, 1, 0, 0);
    backCtx.fillStyle = "#ffffff";
    backCtx.fillRect(0, 0, backCanvas.width, backCanvas.height);
    backCtx.setTransform(ratio, 0, 0, ratio, 0, 0);
    drawList(backCtx, model.get("styles"), background);
  }

  function paint() {
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(backCanvas, 0, 0);
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    drawList(ctx, model.get("styles"), items);
  }

  function fromSnapshot() {
    const s = model.get("snapshot") ?? {};
    background = s.background ?? [];
    items = s.items ?? [];
    readout.textContent = s.readout ?? "";
    paintBackground();
    paint();
    root.dispatchEvent(new CustomEvent("course-frame", {
      bubbles: true, detail: { ack: null, eventTime: null, x: null, y: null, bytes: 0, drawn: true },
    }));
  }

  // -- pointer events, coalesced ---------------------------------------------------------------
  let seq = 0;
  let inflight = null; // {seq, sentAt}
  let pending = null; // the latest move not sent yet
  let pressed = false;
  let lastMove = -Infinity; // time stamp of the last move handled (raw update or pointermove)
  const sent = new Map(); // seq -> {t, x, y} of the pointer event, for the course-frame detail
  let watchdog = null;

  function position(e) {
    const r = canvas.getBoundingClientRect();
    return {
      x: ((e.clientX - r.left) * width) / (r.width || width),
      y: ((e.clientY - r.top) * height) / (r.height || height),
      t: e.timeStamp,
    };
  }

  function post(event, p, button) {
    seq += 1;
    sent.set(seq, p);
    if (sent.size > 64) sent.delete(sent.keys().next().value);
    model.send({ type: "pointer", event, x: p.x, y: p.y, button, seq });
    inflight = { seq, sentAt: performance.now() };
    clearTimeout(watchdog);
    watchdog = setTimeout(() => {
      if (inflight && performance.now() - inflight.sentAt >= LOST_MS) release();
    }, LOST_MS);
  }

  function release() {
    inflight = null;
    if (pending) {
      const p = pending;
      pending = null;
      post("move", p, 0);
    }
  }

  function onDown(e) {
    if (e.button !== 0) return;
    e.preventDefault();
    canvas.setPointerCapture?.(e.pointerId);
    pressed = true;
    pending = null;
    post("down", position(e), 0);
  }

  function onMove(e) {
    if (!pressed || e.timeStamp <= lastMove) return;
    lastMove = e.timeStamp;
    const p = position(e);
    if (inflight) {
      pending = p; // the latest position wins
    } else {
      post("move", p, 0);
    }
  }

  function onUp(e) {
    if (!pressed || (e.type === "pointerup" && e.button !== 0)) return; // pointercancel has no button
    pressed = false;
    pending = null; // the release carries the last position
    post("up", position(e), 0);
  }

  function onMessage(msg) {
    if (!msg || msg.type !== "frame") return;
    if (msg.background) {
      background = msg.background;
      paintBackground();
    }
    if (msg.items) items = msg.items;
    if (typeof msg.readout === "string") readout.textContent = msg.readout;
    if (msg.items || msg.background) paint();
    const answered = msg.ack != null ? sent.get(msg.ack) : null;
    root.dispatchEvent(new CustomEvent("course-frame", {
      bubbles: true,
      detail: {
        ack: msg.ack ?? null,
        eventTime: answered ? answered.t : null,
        x: answered ? answered.x : null,
        y: answered ? answered.y : null,
        bytes: JSON.stringify(msg).length,
        drawn: Boolean(msg.items || msg.background),
      },
    }));
    if (msg.ack != null && inflight && msg.ack >= inflight.seq) release();
  }

  function onResize() {
    resize();
    paintBackground();
    paint();
  }

  const pointer = [["pointerdown", onDown], ["pointermove", onMove], ["pointerup", onUp], ["pointercancel", onUp]];
  if ("onpointerrawupdate" in window) pointer.push(["pointerrawupdate", onMove]);
  const changes = [["msg:custom", onMessage], ["change:snapshot", fromSnapshot], ["change:width", onResize],
    ["change:height", onResize], ["change:styles", onResize]];
  for (const [name, f] of pointer) canvas.addEventListener(name, f);
  for (const [name, f] of changes) model.on(name, f);
  resize();
  fromSnapshot();

  return () => { // the view is removed: drop every listener
    clearTimeout(watchdog);
    for (const [name, f] of pointer) canvas.removeEventListener(name, f);
    for (const [name, f] of changes) model.off(name, f);
  };
}

export default { render };
