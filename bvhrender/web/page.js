// bvhrender gallery: a virtualised grid of clip cards over the JSON data inlined in the page.
// Only the rows in (or near) view exist in the DOM, their nodes recycled as it scrolls, so
// 10,000 clips cost what a screenful does; a card's clip plays only while it is in view or
// hovered. Every text from the data goes in through textContent, never as markup.
"use strict";
(() => {
  const CARD_W = 260, THUMB_H = 195, CARD_H = 292, GAP = 12; // px; page.css reads them as variables
  const OVERSCAN = 1; // rows drawn beyond the view each way, so a scroll shows no gap
  const FLIP_FPS = 24; // at most, for PNG sequences shown as a frame flipper
  const STATUS_ORDER = { failed: 0, skipped: 1, rendered: 2 };

  const $ = (sel, root = document) => root.querySelector(sel);
  const clips = JSON.parse($("#clips").textContent).clips;
  const grid = $("#grid"), filter = $("#filter"), sort = $("#sort"), count = $("#count");
  const viewer = $("#viewer"), empty = $("#empty");
  grid.style.setProperty("--card-w", CARD_W + "px");
  grid.style.setProperty("--card-h", CARD_H + "px");
  grid.style.setProperty("--thumb-h", THUMB_H + "px");

  const lower = (s) => (s || "").toLowerCase();
  const haystack = clips.map((c) => [c.name, c.path, c.input, c.caption, c.error].map(lower).join("\n"));
  const collator = new Intl.Collator(undefined, { numeric: true, sensitivity: "base" });

  let shown = clips.map((_, i) => i); // clip indices, in the order shown
  let columns = 1, rows = 0, selected = -1; // selected: a position in `shown`
  const live = new Map(); // position in `shown` -> card node on screen
  const spare = []; // card nodes off screen, for reuse

  // -- filtering and sorting ------------------------------------------------------------------
  function globRegex(pattern) {
    // ** any folders, * any characters but '/', ? one of them; matched against a whole path
    let re = "";
    for (let i = 0; i < pattern.length; i++) {
      const ch = pattern[i];
      if (ch === "*" && pattern[i + 1] === "*") { re += ".*"; i++; if (pattern[i + 1] === "/") { re += "(?:/|)"; i++; } }
      else if (ch === "*") re += "[^/]*";
      else if (ch === "?") re += "[^/]";
      else re += ch.replace(/[\\^$.|+()[\]{}]/g, "\\$&");
    }
    return new RegExp("^(?:.*/)?" + re + "$", "i");
  }

  function matcher(query) {
    const q = query.trim();
    if (!q) return null;
    if (/[*?]/.test(q)) {
      const re = globRegex(q);
      return (i) => re.test(clips[i].path) || re.test(clips[i].input);
    }
    const needle = q.toLowerCase();
    return (i) => haystack[i].includes(needle);
  }

  const numeric = (key) => (a, b) => (clips[b][key] ?? -1) - (clips[a][key] ?? -1); // longest first
  const byName = (a, b) => collator.compare(clips[a].path, clips[b].path);
  const ORDERS = {
    name: byName,
    duration: (a, b) => numeric("duration")(a, b) || byName(a, b),
    frames: (a, b) => (clips[b].clip_frames ?? clips[b].frames ?? -1) - (clips[a].clip_frames ?? clips[a].frames ?? -1)
      || byName(a, b),
    status: (a, b) => STATUS_ORDER[clips[a].status] - STATUS_ORDER[clips[b].status] || byName(a, b),
  };

  function update() {
    const keep = matcher(filter.value);
    const picked = [];
    for (let i = 0; i < clips.length; i++) if (!keep || keep(i)) picked.push(i);
    picked.sort(ORDERS[sort.value] || byName);
    const current = selected >= 0 ? shown[selected] : -1;
    shown = picked;
    selected = current >= 0 ? shown.indexOf(current) : -1;
    const failed = shown.reduce((n, i) => n + (clips[i].status === "failed"), 0);
    const skipped = shown.reduce((n, i) => n + (clips[i].status === "skipped"), 0);
    count.textContent = `${shown.length} of ${clips.length} shown` + (failed ? ` · ${failed} failed` : "")
      + (skipped ? ` · ${skipped} skipped` : "");
    empty.hidden = shown.length > 0;
    for (const [pos, node] of live) release(node, pos);
    layout();
  }

  // -- the virtual grid -----------------------------------------------------------------------
  function layout() {
    columns = Math.max(1, Math.floor((grid.clientWidth + GAP) / (CARD_W + GAP)));
    rows = Math.ceil(shown.length / columns);
    grid.style.height = rows ? rows * (CARD_H + GAP) - GAP + "px" : "0";
    for (const [pos, node] of live) release(node, pos);
    draw();
  }

  function draw() {
    const top = grid.getBoundingClientRect().top, rowH = CARD_H + GAP;
    const first = Math.max(0, Math.floor(-top / rowH) - OVERSCAN);
    const last = Math.min(rows - 1, Math.floor((window.innerHeight - top) / rowH) + OVERSCAN);
    const from = first * columns, to = Math.min(shown.length, (last + 1) * columns);
    for (const [pos, node] of live) if (pos < from || pos >= to) release(node, pos);
    const left = Math.max(0, (grid.clientWidth - (columns * (CARD_W + GAP) - GAP)) / 2);
    for (let pos = from; pos < to; pos++) {
      if (live.has(pos)) continue;
      const node = spare.pop() || makeCard();
      fill(node, pos);
      node.style.transform = `translate(${left + (pos % columns) * (CARD_W + GAP)}px, ${Math.floor(pos / columns) * rowH}px)`;
      grid.appendChild(node);
      live.set(pos, node);
      seen.observe(node);
    }
  }

  let queued = false;
  const redraw = () => { if (!queued) { queued = true; requestAnimationFrame(() => { queued = false; draw(); }); } };

  function makeCard() {
    const node = document.createElement("article");
    node.className = "card";
    node.setAttribute("role", "option");
    node.innerHTML = '<div class="thumb"><img class="poster" alt="" loading="lazy" decoding="async">'
      + '<span class="badge"></span></div><div class="meta"><div class="name"></div><div class="path"></div>'
      + '<div class="facts"></div><div class="caption"></div><div class="error"></div></div>'; // fixed markup only
    node.addEventListener("mouseenter", () => { node.hovered = true; start(node); });
    node.addEventListener("mouseleave", () => { node.hovered = false; if (node.inView) unflip(node); else stop(node); });
    node.addEventListener("click", () => { select(node.pos); open(); });
    return node;
  }

  function release(node, pos) {
    seen.unobserve(node);
    stop(node);
    node.inView = node.hovered = false;
    node.remove();
    live.delete(pos);
    spare.push(node);
  }

  const fixed = (v, digits) => (v == null ? null : Number(v).toFixed(digits).replace(/\.?0+$/, ""));
  const unitsShort = (u) => (u ? u.split(",")[0] : null);

  function facts(c) {
    const frames = c.clip_frames ?? (c.frames || null);
    return [frames != null && `${frames} frames`, c.duration != null && `${fixed(c.duration, 2)} s`,
      c.fps != null && `${fixed(c.fps, 2)} fps`, c.joints != null && `${c.joints} joints`,
      c.up_axis && `${c.up_axis.toUpperCase()} up`, unitsShort(c.units), c.camera].filter(Boolean).join(" · ");
  }

  function fill(node, pos) {
    const c = clips[shown[pos]];
    node.pos = pos;
    node.clip = c;
    node.className = "card " + c.status + (pos === selected ? " selected" : "");
    node.setAttribute("aria-selected", pos === selected ? "true" : "false");
    const img = $(".poster", node), still = c.poster || (c.kind === "png" || c.kind === "gif" ? c.src : null);
    if (still) img.src = still; else img.removeAttribute("src");
    $(".badge", node).textContent = c.status === "rendered" ? "" : c.status;
    $(".name", node).textContent = c.name;
    $(".name", node).title = c.name;
    $(".path", node).textContent = c.path;
    $(".path", node).title = c.path;
    $(".facts", node).textContent = facts(c);
    $(".caption", node).textContent = c.caption || "";
    $(".caption", node).title = c.caption || "";
    $(".error", node).textContent = c.error || "";
  }

  // -- playing: only cards in view, or hovered ------------------------------------------------
  const seen = new IntersectionObserver((entries) => {
    for (const e of entries) {
      e.target.inView = e.isIntersecting;
      if (e.isIntersecting) start(e.target); else if (!e.target.hovered) stop(e.target);
    }
  }, { threshold: 0.25 });

  function start(node) {
    const c = node.clip;
    if (!c || !c.src) return;
    if (c.kind === "png") { // a sequence flips through its frames only while hovered: many at once would flood
      if (node.hovered && !node.flip) node.flip = flipper($(".poster", node), c);
      return;
    }
    if (node.playing) return;
    node.playing = true;
    if (c.kind === "mp4") {
      const video = node.video || (node.video = Object.assign(document.createElement("video"),
        { muted: true, loop: true, playsInline: true, preload: "auto" }));
      video.onerror = () => video.remove(); // a browser without H.264 keeps showing the poster
      video.src = c.src;
      $(".thumb", node).insertBefore(video, $(".badge", node));
      video.play().catch(() => {}); // a page without a user gesture may play muted video only
    } else if (c.kind === "gif") {
      $(".poster", node).src = c.src;
    }
  }

  function unflip(node) {
    if (!node.flip) return;
    clearInterval(node.flip);
    node.flip = null;
    $(".poster", node).src = node.clip.poster || node.clip.src;
  }

  function stop(node) {
    unflip(node);
    if (!node.playing) return;
    node.playing = false;
    if (node.video) {
      node.video.pause();
      node.video.removeAttribute("src");
      node.video.load(); // frees its decoder
      node.video.remove();
    }
    if (node.clip.kind === "gif") $(".poster", node).src = node.clip.poster || node.clip.src;
  }

  function flipper(img, c) {
    const total = c.frames || 1, pad = (n) => String(n).padStart(c.digits, "0");
    let n = 0;
    return setInterval(() => { n = (n + 1) % total; img.src = c.seq + pad(n) + ".png"; },
      1000 / Math.min(FLIP_FPS, c.fps || FLIP_FPS));
  }

  // -- selection, keyboard and the large view -------------------------------------------------
  function select(pos) {
    if (!shown.length) return;
    pos = Math.max(0, Math.min(shown.length - 1, pos));
    const old = live.get(selected);
    if (old) { old.classList.remove("selected"); old.setAttribute("aria-selected", "false"); }
    selected = pos;
    const rowTop = grid.getBoundingClientRect().top + window.scrollY + Math.floor(pos / columns) * (CARD_H + GAP);
    const headerH = $("header").offsetHeight;
    if (rowTop < window.scrollY + headerH) window.scrollTo(0, rowTop - headerH - GAP);
    else if (rowTop + CARD_H > window.scrollY + window.innerHeight) window.scrollTo(0, rowTop + CARD_H + GAP - window.innerHeight);
    draw();
    const node = live.get(pos);
    if (node) { node.classList.add("selected"); node.setAttribute("aria-selected", "true"); }
    if (!viewer.hidden) show();
  }

  let viewFlip = null;
  function open() { if (selected >= 0) { viewer.hidden = false; show(); } }
  function close() {
    viewer.hidden = true;
    clearInterval(viewFlip);
    $(".stage", viewer).replaceChildren();
  }

  function show() {
    const c = clips[shown[selected]], stage = $(".stage", viewer);
    clearInterval(viewFlip);
    stage.replaceChildren();
    if (c.kind === "mp4") {
      stage.appendChild(Object.assign(document.createElement("video"),
        { src: c.src, muted: true, loop: true, autoplay: true, controls: true, playsInline: true }));
    } else if (c.src) {
      const img = Object.assign(document.createElement("img"), { src: c.src, alt: "" });
      stage.appendChild(img);
      if (c.kind === "png") viewFlip = flipper(img, c);
    } else {
      stage.appendChild(Object.assign(document.createElement("p"), { className: "error", textContent: c.error || "" }));
    }
    $(".name", viewer).textContent = c.name;
    $(".caption", viewer).textContent = c.caption || "";
    $(".error", viewer).textContent = c.error || "";
    const rows = [["status", c.status], ["path", c.path], ["input", c.input], ["frames", c.clip_frames],
      ["duration", c.duration != null && fixed(c.duration, 3) + " s"], ["frame rate", c.fps != null && fixed(c.fps, 3) + " fps"],
      ["joints", c.joints], ["skeleton", c.skeleton], ["up axis", c.up_axis && c.up_axis.toUpperCase()], ["units", c.units],
      ["camera", c.camera], ["rendered", c.frames ? `${c.frames} frames in ${fixed(c.seconds, 2)} s` : null]];
    const dl = $(".info", viewer);
    dl.replaceChildren();
    for (const [key, value] of rows) {
      if (value == null || value === false || value === "") continue;
      dl.append(Object.assign(document.createElement("dt"), { textContent: key }),
        Object.assign(document.createElement("dd"), { textContent: String(value) }));
    }
  }

  document.addEventListener("keydown", (e) => {
    if (!viewer.hidden) {
      if (e.key === "Escape") close();
      else if (e.key === "ArrowLeft" || e.key === "ArrowUp") select(selected - 1);
      else if (e.key === "ArrowRight" || e.key === "ArrowDown") select(selected + 1);
      else return;
      e.preventDefault();
      return;
    }
    if (e.target === filter || e.target === sort) {
      if ((e.key === "Enter" || e.key === "ArrowDown") && e.target === filter) { filter.blur(); select(Math.max(0, selected)); e.preventDefault(); }
      else if (e.key === "Escape" && e.target === filter) { filter.value = ""; update(); }
      return;
    }
    const moves = { ArrowLeft: -1, ArrowRight: 1, ArrowUp: -columns, ArrowDown: columns, Home: -Infinity, End: Infinity };
    if (e.key in moves) {
      const step = moves[e.key];
      select(!Number.isFinite(step) ? (step < 0 ? 0 : shown.length - 1) : selected < 0 ? 0 : selected + step);
    } else if (e.key === "Enter") open();
    else if (e.key === "/") filter.focus();
    else return;
    e.preventDefault();
  });

  $(".close", viewer).addEventListener("click", close);
  viewer.addEventListener("click", (e) => { if (e.target === viewer) close(); });
  filter.addEventListener("input", update);
  sort.addEventListener("change", update);
  window.addEventListener("scroll", redraw, { passive: true });
  window.addEventListener("resize", () => requestAnimationFrame(layout));

  update();
  document.documentElement.dataset.ready = String(performance.now()); // tests and the bench wait on it
})();
