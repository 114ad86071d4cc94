// Open a `hybrid run` MCAP log with a Foxglove layout in Lichtblick's web build (headless
// Chromium through playwright-core) and check what the layout's panels show. Run it through
// scripts/viewer-check.sh, which builds Lichtblick and makes the log:
//
//   node check.mjs --web DIR/web/.webpack --log LOG.mcap --layout LAYOUT.json --chromium PATH
//                  [--out DIR] [--wait SECONDS] [--time SECONDS] [--allow-missing]
//
// --wait: how long the log may take to load (default 180 s); --time: the playback time the
// panels are checked and shot at, in seconds from the log's start (default: the first message
// of a jump topic the layout shows, else a quarter of the way through); --allow-missing: a
// layout topic that the log does not have is a warning, not a failure.
//
// Everything about the layout (panels, topics, plot series) is read from the layout JSON.
// VIEWER_CHECK_DEBUG=DIR writes each plot canvas there and prints the colour counts.
// Exit status: 0 all checks pass (warnings are printed), 1 a check failed, 2 a setup error.

import fs from "node:fs";
import http from "node:http";
import path from "node:path";
import process from "node:process";

import { chromium } from "playwright-core";

// --- arguments ---------------------------------------------------------------------------------
function parseArgs(argv) {
  const opts = { wait: 180, allowMissing: false, width: 1280, height: 800 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const next = () => {
      if (i + 1 >= argv.length) fatal(`${a} needs a value`);
      return argv[++i];
    };
    if (a === "--web") opts.web = next();
    else if (a === "--log") opts.log = next();
    else if (a === "--layout") opts.layout = next();
    else if (a === "--chromium") opts.chromium = next();
    else if (a === "--out") opts.out = next();
    else if (a === "--wait") opts.wait = Number(next());
    else if (a === "--allow-missing") opts.allowMissing = true;
    else if (a === "--time") opts.time = Number(next());
    else fatal(`unknown argument ${a}`);
  }
  for (const k of ["web", "log", "layout", "chromium"]) if (!opts[k]) fatal(`--${k} is required`);
  return opts;
}

function fatal(msg) {
  console.error(`viewer-check: ${msg}`);
  process.exit(2);
}

// --- the layout --------------------------------------------------------------------------------
// The topic of a message path: `/a/b.c.d` -> `/a/b`; `"/a.b".c` -> `/a.b` (Lichtblick quotes
// topic names with dots); `/a/b{x==1}.c` and `/a/b[0]` -> `/a/b`.
export function topicOfPath(p) {
  if (typeof p !== "string") return undefined;
  const s = p.trim();
  if (s.startsWith('"')) {
    const end = s.indexOf('"', 1);
    return end > 1 ? s.slice(1, end).replace(/\\"/g, '"') : undefined;
  }
  if (!s.startsWith("/")) return undefined;
  const m = /^\/[^.{[\s]*/.exec(s);
  return m && m[0].length > 1 ? m[0] : undefined;
}

// Every topic a panel config references: message paths in any string field, and the keys of
// any `topics` object (the 3D panel's per-topic settings).
function topicsOfConfig(config) {
  const topics = new Set();
  const walk = (v, key) => {
    if (typeof v === "string") {
      const t = topicOfPath(v);
      if (t) topics.add(t);
    } else if (Array.isArray(v)) {
      v.forEach((x) => walk(x, key));
    } else if (v && typeof v === "object") {
      for (const [k, x] of Object.entries(v)) {
        if (k === "topics" && x && typeof x === "object" && !Array.isArray(x)) {
          for (const t of Object.keys(x)) if (t.startsWith("/")) topics.add(t);
        }
        walk(x, k);
      }
    }
  };
  walk(config);
  return [...topics];
}

function leavesOfMosaic(node, out = []) {
  if (typeof node === "string") out.push(node);
  else if (node && typeof node === "object") {
    leavesOfMosaic(node.first, out);
    leavesOfMosaic(node.second, out);
  }
  return out;
}

function readLayout(file) {
  const json = JSON.parse(fs.readFileSync(file, "utf8"));
  const configById = json.configById ?? {};
  const shown = new Set(leavesOfMosaic(json.layout));
  const panels = Object.entries(configById).map(([id, config]) => ({
    id,
    type: id.split("!")[0],
    title: config.title,
    config,
    inLayout: shown.has(id),
    topics: topicsOfConfig(config),
    series:
      id.startsWith("Plot!") && Array.isArray(config.paths)
        ? config.paths.map((p, i) => ({
            index: i,
            value: p.value,
            label: p.label ?? p.value,
            enabled: p.enabled !== false,
            topic: topicOfPath(p.value),
          }))
        : [],
  }));
  for (const id of shown) {
    if (!configById[id]) panels.push({ id, type: id.split("!")[0], config: {}, inLayout: true, topics: [], series: [] });
  }
  return { json, panels };
}

// --- the log's own summary (no decompression: channels, statistics, message indexes) -------
// Enough of the MCAP format (https://mcap.dev/spec) to list channels and message log times,
// so the report can say what the file holds independently of the viewer.
export function readMcapSummary(file) {
  const fd = fs.openSync(file, "r");
  try {
    const size = fs.fstatSync(fd).size;
    const read = (pos, len) => {
      const b = Buffer.alloc(len);
      fs.readSync(fd, b, 0, len, pos);
      return b;
    };
    const magic = Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]);
    if (size < 8 + 29 + 8 || !read(0, 8).equals(magic) || !read(size - 8, 8).equals(magic)) {
      throw new Error("not an MCAP file (magic)");
    }
    const footer = read(size - 8 - 29, 29);
    if (footer[0] !== 0x02) throw new Error("no MCAP footer");
    const summaryStart = Number(footer.readBigUInt64LE(9));
    if (summaryStart === 0) throw new Error("the MCAP file has no summary section");
    const summary = read(summaryStart, size - 8 - 29 - summaryStart);
    const schemas = new Map();
    const channels = new Map();
    const chunkIndexes = [];
    let stats;
    let pos = 0;
    const str = (b, o) => {
      const n = b.readUInt32LE(o);
      return [b.toString("utf8", o + 4, o + 4 + n), o + 4 + n];
    };
    while (pos + 9 <= summary.length) {
      const op = summary[pos];
      const len = Number(summary.readBigUInt64LE(pos + 1));
      const body = summary.subarray(pos + 9, pos + 9 + len);
      pos += 9 + len;
      if (op === 0x03) {
        const id = body.readUInt16LE(0);
        const [name] = str(body, 2);
        schemas.set(id, name);
      } else if (op === 0x04) {
        const id = body.readUInt16LE(0);
        const schemaId = body.readUInt16LE(2);
        const [topic, o1] = str(body, 4);
        const [encoding] = str(body, o1);
        channels.set(id, { id, topic, schemaId, encoding });
      } else if (op === 0x08) {
        const start = body.readBigUInt64LE(0);
        const end = body.readBigUInt64LE(8);
        const mapLen = body.readUInt32LE(32);
        const offsets = new Map();
        for (let o = 36; o < 36 + mapLen; o += 10) {
          offsets.set(body.readUInt16LE(o), Number(body.readBigUInt64LE(o + 2)));
        }
        chunkIndexes.push({ start, end, offsets });
      } else if (op === 0x0b) {
        const mapOff = 8 + 2 + 4 + 4 + 4 + 4 + 8 + 8;
        const counts = new Map();
        const mapLen = body.readUInt32LE(mapOff);
        for (let o = mapOff + 4; o < mapOff + 4 + mapLen; o += 10) {
          counts.set(body.readUInt16LE(o), Number(body.readBigUInt64LE(o + 2)));
        }
        stats = {
          messageCount: Number(body.readBigUInt64LE(0)),
          start: body.readBigUInt64LE(26),
          end: body.readBigUInt64LE(34),
          counts,
        };
      }
    }
    // Log times of each channel's messages, from the message index records after each chunk.
    const times = new Map();
    for (const ci of chunkIndexes) {
      for (const [channelId, offset] of ci.offsets) {
        const head = read(offset, 9);
        if (head[0] !== 0x07) continue;
        const rec = read(offset + 9, Number(head.readBigUInt64LE(1)));
        const n = rec.readUInt32LE(2);
        const list = times.get(channelId) ?? [];
        for (let o = 6; o < 6 + n; o += 16) list.push(rec.readBigUInt64LE(o));
        times.set(channelId, list);
      }
    }
    const topics = new Map();
    for (const ch of channels.values()) {
      const t = (times.get(ch.id) ?? []).sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
      topics.set(ch.topic, {
        topic: ch.topic,
        schema: schemas.get(ch.schemaId) ?? "",
        encoding: ch.encoding,
        count: stats?.counts.get(ch.id) ?? t.length,
        first: t[0],
        last: t[t.length - 1],
      });
    }
    return { size, start: stats?.start ?? 0n, end: stats?.end ?? 0n, topics };
  } finally {
    fs.closeSync(fd);
  }
}

// --- a local server: the web build, the log (with HTTP Range) and the layout ------------------
const TYPES = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript; charset=utf-8",
  ".mjs": "text/javascript; charset=utf-8",
  ".css": "text/css; charset=utf-8",
  ".json": "application/json",
  ".wasm": "application/wasm",
  ".svg": "image/svg+xml",
  ".png": "image/png",
  ".ico": "image/x-icon",
  ".woff": "font/woff",
  ".woff2": "font/woff2",
  ".ttf": "font/ttf",
  ".map": "application/json",
  ".txt": "text/plain",
  ".mcap": "application/octet-stream",
};

function serveFile(req, res, file) {
  let stat;
  try {
    stat = fs.statSync(file);
    if (!stat.isFile()) throw new Error("not a file");
  } catch {
    res.writeHead(404, { "content-type": "text/plain" });
    res.end("not found\n");
    return;
  }
  const headers = {
    "content-type": TYPES[path.extname(file).toLowerCase()] ?? "application/octet-stream",
    "accept-ranges": "bytes",
    "last-modified": stat.mtime.toUTCString(),
    "cache-control": "no-cache",
    "access-control-allow-origin": "*",
    "access-control-expose-headers": "accept-ranges, content-length, content-range",
  };
  let start = 0;
  let end = stat.size - 1;
  let status = 200;
  const range = req.headers.range;
  if (range) {
    const m = /^bytes=(\d*)-(\d*)$/.exec(range.trim());
    if (!m || (m[1] === "" && m[2] === "")) {
      res.writeHead(416, { ...headers, "content-range": `bytes */${stat.size}` });
      res.end();
      return;
    }
    if (m[1] === "") {
      start = Math.max(0, stat.size - Number(m[2]));
    } else {
      start = Number(m[1]);
      if (m[2] !== "") end = Math.min(end, Number(m[2]));
    }
    if (start > end || start >= stat.size) {
      res.writeHead(416, { ...headers, "content-range": `bytes */${stat.size}` });
      res.end();
      return;
    }
    status = 206;
    headers["content-range"] = `bytes ${start}-${end}/${stat.size}`;
  }
  headers["content-length"] = String(end - start + 1);
  res.writeHead(status, headers);
  if (req.method === "HEAD") {
    res.end();
    return;
  }
  const stream = fs.createReadStream(file, { start, end });
  stream.pipe(res);
  res.on("close", () => stream.destroy());
}

function startServer(opts) {
  const webRoot = path.resolve(opts.web);
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, "http://localhost");
    const p = decodeURIComponent(url.pathname);
    if (p === "/__viewer/log.mcap") return serveFile(req, res, opts.log);
    if (p === "/__viewer/layout.json") return serveFile(req, res, opts.layout);
    let file = path.join(webRoot, p);
    if (!file.startsWith(webRoot)) {
      res.writeHead(403);
      res.end();
      return;
    }
    if (p.endsWith("/")) file = path.join(file, "index.html");
    serveFile(req, res, file);
  });
  return new Promise((resolve, reject) => {
    server.once("error", reject);
    server.listen(0, "127.0.0.1", () => resolve(server));
  });
}

// --- the page ----------------------------------------------------------------------------------
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// Set while the checker itself changes the page (hiding plot series): console output then is
// the checker's doing, not the layout's.
let checkerActing = false;
let windowSize = { width: 1280, height: 800 };
const NS = 1_000_000_000n;
const secs = (ns) => (ns === undefined ? "-" : (Number(ns) / 1e9).toFixed(3));

// Text a panel shows instead of data (Lichtblick's EmptyState and error boundary strings).
const PLACEHOLDERS = [
  /Waiting for [^\n]*/i,
  /Waiting to diff[^\n]*/i,
  /No data( available)?/i,
  /No topic selected/i,
  /No topics available/i,
  /No messages[^\n]*/i,
  /Unknown panel type[^\n]*/i,
  /This panel encountered an unexpected error/i,
  /Something went wrong in this panel/i,
];

class Report {
  constructor() {
    this.failures = [];
    this.warnings = [];
    this.lines = [];
  }
  fail(msg) {
    this.failures.push(msg);
    this.lines.push(`  FAIL ${msg}`);
  }
  warn(msg) {
    this.warnings.push(msg);
    this.lines.push(`  WARN ${msg}`);
  }
  ok(msg) {
    this.lines.push(`  ok   ${msg}`);
  }
  section(title) {
    this.lines.push("", `${title}:`);
  }
  note(msg) {
    this.lines.push(`       ${msg}`);
  }
}

function panelSelector(id) {
  return `[data-testid~="${id.replace(/\\/g, "\\\\").replace(/"/g, '\\"')}"]`;
}

async function rectOf(locator) {
  const b = await locator.boundingBox();
  return b ? { x: b.x, y: b.y, width: b.width, height: b.height } : undefined;
}

function union(rects) {
  const x0 = Math.min(...rects.map((r) => r.x));
  const y0 = Math.min(...rects.map((r) => r.y));
  const x1 = Math.max(...rects.map((r) => r.x + r.width));
  const y1 = Math.max(...rects.map((r) => r.y + r.height));
  return { x: x0, y: y0, width: x1 - x0, height: y1 - y0 };
}

// Wait until the playback bar shows the whole log loaded (Lichtblick's ProgressPlot: one range
// of 100 %, no loading stripes).
async function waitLoaded(page, timeoutMs) {
  const t0 = Date.now();
  let last;
  while (Date.now() - t0 < timeoutMs) {
    last = await page.evaluate(() => {
      const ranges = [...document.querySelectorAll("[class*='ProgressPlot-range']")].map((e) => ({
        left: parseFloat(e.style.left || "0"),
        width: parseFloat(e.style.width || "0"),
      }));
      const loading = document.querySelectorAll("[class*='ProgressPlot-loadingIndicator']").length > 0;
      return { ranges, loading };
    });
    const full = last.ranges.some((r) => r.left <= 0.01 && r.width >= 99.9);
    if (full && !last.loading) return { loaded: true, ms: Date.now() - t0 };
    await sleep(500);
  }
  return { loaded: false, ms: Date.now() - t0, last };
}

// Wait until a region stops changing (two equal screenshots in a row).
async function waitStill(page, clip, timeoutMs = 15000) {
  const t0 = Date.now();
  let prev;
  while (Date.now() - t0 < timeoutMs) {
    const png = await page.screenshot({ clip, animations: "disabled" });
    if (prev && png.equals(prev)) return png;
    prev = png;
    await sleep(700);
  }
  return prev;
}

// Decode a PNG in a blank page and count, for each colour, the pixels that are that colour or
// an antialiased blend of it with the background (the most common colour), outside the masked
// rectangles (PNG coordinates). Also counts the reddish and greenish pixels (the 3D panel's
// X and Y axes).
async function countColours(scratch, png, colours, masks) {
  return scratch.evaluate(
    async ({ b64, colours, masks }) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement("canvas");
      c.width = img.width;
      c.height = img.height;
      const g = c.getContext("2d", { willReadFrequently: true });
      g.drawImage(img, 0, 0);
      const data = g.getImageData(0, 0, c.width, c.height).data;
      const inMask = (x, y) => masks.some((m) => x >= m.x && x < m.x + m.width && y >= m.y && y < m.y + m.height);
      const hist = new Map();
      for (let i = 0; i < data.length; i += 4) {
        const k = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
        hist.set(k, (hist.get(k) ?? 0) + 1);
      }
      const bgKey = [...hist.entries()].sort((a, b) => b[1] - a[1])[0]?.[0] ?? 0xffffff;
      const bg = [(bgKey >> 16) & 255, (bgKey >> 8) & 255, bgKey & 255];
      const targets = colours.map((s) => {
        const t = (String(s).match(/\d+(\.\d+)?/g) ?? []).slice(0, 3).map(Number);
        if (t.length < 3) return undefined;
        const d = [t[0] - bg[0], t[1] - bg[1], t[2] - bg[2]];
        return { d, dd: d[0] * d[0] + d[1] * d[1] + d[2] * d[2] };
      });
      const counts = targets.map(() => 0);
      let red = 0;
      let green = 0;
      for (let y = 0; y < c.height; y++) {
        for (let x = 0; x < c.width; x++) {
          if (inMask(x, y)) continue;
          const i = (y * c.width + x) * 4;
          const p = [data[i], data[i + 1], data[i + 2]];
          if (p[0] > 100 && p[0] > 1.8 * p[1] && p[0] > 1.8 * p[2]) red++;
          if (p[1] > 100 && p[1] > 1.5 * p[0] && p[1] > 1.5 * p[2]) green++;
          const q = [p[0] - bg[0], p[1] - bg[1], p[2] - bg[2]];
          for (let k = 0; k < targets.length; k++) {
            const t = targets[k];
            if (!t || t.dd < 900) continue;
            const a = (q[0] * t.d[0] + q[1] * t.d[1] + q[2] * t.d[2]) / t.dd;
            if (a < 0.4 || a > 1.15) continue;
            const r = Math.abs(q[0] - a * t.d[0]) + Math.abs(q[1] - a * t.d[1]) + Math.abs(q[2] - a * t.d[2]);
            if (r <= 18) counts[k]++;
          }
        }
      }
      return { counts, red, green, bg };
    },
    { b64: png.toString("base64"), colours, masks },
  );
}

// Seek by typing the time (seconds since the epoch, Lichtblick's "SEC" format) into the
// playback time field.
async function seek(page, ns) {
  const input = page.locator('[data-testid="PlaybackTime-text"] input').first();
  await input.click();
  await input.fill(`${ns / NS}.${String(ns % NS).padStart(9, "0")}`);
  await input.press("Enter");
  await sleep(300);
  await input.evaluate((e) => e.blur());
  await sleep(500);
  return playbackTime(page);
}

async function playbackTime(page) {
  return page.locator('[data-testid="PlaybackTime-text"] input').first().inputValue().catch(() => "?");
}

// Facts of one panel, read in the page.
async function panelFacts(page, id) {
  return page.evaluate((sel) => {
    const el = document.querySelector(sel);
    if (!el) return { found: false };
    const box = (e) => {
      const b = e.getBoundingClientRect();
      return { x: b.x, y: b.y, width: b.width, height: b.height };
    };
    const header = el.querySelector("header");
    const title = header?.querySelector(".MuiTypography-root")?.textContent ?? "";
    const logsButton = header?.querySelector('button[title^="Show logs"]');
    const canvases = [...el.querySelectorAll("canvas")].map(box).sort((a, b) => b.width * b.height - a.width * a.height);
    const legend = [...el.querySelectorAll('[data-testid="plot-legend-row-path-label"]')].map((label) => {
      const row = label.parentElement?.parentElement;
      const check = row?.querySelector('[title="Toggle visibility"]');
      return {
        label: label.textContent ?? "",
        color: check ? getComputedStyle(check).color : undefined,
        checked: !!row?.querySelector('input[type="checkbox"]')?.checked,
        error: !!row?.querySelector(".MuiSvgIcon-colorError, svg[class*='errorIcon']"),
      };
    });
    const legendBox = (() => {
      const l = el.querySelector('[data-testid="plot-legend-row-path-label"]');
      const root = l?.closest("[class*='-grid']") ?? l?.parentElement?.parentElement?.parentElement;
      return root ? box(root) : undefined;
    })();
    const body = header?.nextElementSibling ?? el;
    return {
      found: true,
      rect: box(el),
      title,
      logs: logsButton?.getAttribute("title") ?? "",
      logsEnabled: logsButton ? !logsButton.disabled : false,
      text: body.innerText ?? "",
      canvases,
      legend,
      legendBox,
    };
  }, panelSelector(id));
}

async function openLeftTab(page, testid) {
  if ((await page.locator('[data-testid="sidebar-left"]').count()) === 0) {
    await page.click('[data-testid="left-sidebar-button"]');
    await sleep(400);
  }
  await page.click(`[data-testid="${testid}"]`);
  await sleep(400);
}

async function closeLeftSidebar(page) {
  const close = page.locator('[data-testid="sidebar-close-left"]');
  if (await close.count()) {
    await close.click();
    await sleep(400);
  }
}

// The data source's topic list (left sidebar, "Topics"): name and schema of the rows that the
// filter box leaves for each name (the list is virtualised, so each is looked up by filter).
async function topicList(page, names) {
  await openLeftTab(page, "topics-left");
  const sidebar = page.locator('[data-testid="sidebar-left"]');
  const input = sidebar.locator('input[placeholder^="Filter by topic"]').first();
  const found = new Map();
  for (const name of names) {
    await input.fill(name);
    await sleep(250);
    // A row's name is its first body2 text without the "from …" alias caption inside it
    // (HighlightChars splits the name into spans); the schema is the caption after it.
    const exact = await sidebar.locator('[data-testid="topic-row"]').evaluateAll((rows, name) => {
      for (const r of rows) {
        const first = r.querySelector(".MuiTypography-body2");
        const own = [...(first?.childNodes ?? [])]
          .filter((n) => !(n.classList && n.classList.contains("MuiTypography-caption")))
          .map((n) => n.textContent)
          .join("");
        const schema = [...r.querySelectorAll(".MuiTypography-caption")].find((c) => !first?.contains(c))?.textContent ?? "";
        if (own === name) return { name: own, schema };
      }
      return undefined;
    }, name);
    if (exact) found.set(name, exact);
  }
  await input.fill("");
  return found;
}

// Lichtblick's alerts list (left sidebar, "Alerts"): message, severity (from the icon colour)
// and the detail text.
async function alertList(page) {
  await openLeftTab(page, "alerts-left");
  return page.locator('[data-testid="sidebar-left"] .MuiAccordion-root').evaluateAll((items) =>
    items.map((a) => {
      const summary = a.querySelector(".MuiAccordionSummary-root");
      const fill = summary?.querySelector("svg[fill]")?.getAttribute("fill") ?? "";
      const hex = /^#([0-9a-f]{6})$/i.exec(fill);
      let severity = "info";
      if (hex) {
        const n = parseInt(hex[1], 16);
        const [r, g, b] = [(n >> 16) & 255, (n >> 8) & 255, n & 255];
        if (r > 180 && g < 110) severity = "error";
        else if (r > 180 && g >= 110 && b < 120) severity = "warn";
      }
      const message = summary?.getAttribute("title") ?? summary?.textContent ?? "";
      const details = (a.querySelector(".MuiAccordionDetails-root, .MuiCollapse-root")?.textContent ?? "").trim();
      return { message, severity, details };
    }),
  );
}

// Toasts (notistack) on screen now.
async function toasts(page) {
  return page.evaluate(() =>
    [...document.querySelectorAll("#notistack-snackbar, [class*='notistack-Snackbar'] [role='alert'], .notistack-MuiContent")]
      .map((e) => (e.textContent ?? "").trim())
      .filter(Boolean),
  );
}

// A panel's own log list (toolbar "Show logs (N)").
async function panelLogs(page, id) {
  const panel = page.locator(panelSelector(id));
  const button = panel.locator('header button[title^="Show logs"]');
  if ((await button.count()) === 0 || (await button.isDisabled())) return [];
  await button.click();
  await sleep(400);
  const items = await panel.locator("li").evaluateAll((lis) =>
    lis.map((li) => (li.querySelector(".MuiListItemText-primary")?.textContent ?? li.textContent ?? "").trim()).filter(Boolean),
  );
  const close = panel.locator('button[title="Close logs"]');
  if (await close.count()) await close.click();
  await sleep(200);
  return items.filter((t) => !/^No logs yet/.test(t));
}

// A panel's settings tree (opened from its toolbar): text, node/field errors (tooltips of the
// error icons) and, for the 3D panel, the frame names under "Transforms".
async function panelSettings(page, id) {
  const panel = page.locator(panelSelector(id));
  const button = panel.locator('header button[title="Settings"]');
  if ((await button.count()) === 0) return undefined;
  await button.click();
  await sleep(800);
  const sidebar = page.locator('[data-testid="sidebar-left"]');
  const errors = [];
  const icons = sidebar.locator(".MuiSvgIcon-colorError");
  const n = await icons.count();
  for (let i = 0; i < n; i++) {
    await icons.nth(i).hover();
    await sleep(350);
    const tip = (await page.locator('[role="tooltip"]').allInnerTexts()).join(" ").trim();
    errors.push(tip || "(error icon without a tooltip)");
    await page.mouse.move(1, 1);
    await sleep(150);
  }
  const text = await sidebar.innerText();
  let frames;
  const tf = sidebar.getByText(/^Transforms \(\d+\)$/).first();
  if (await tf.count()) {
    await tf.click();
    await sleep(500);
    const after = await sidebar.innerText();
    const lines = after.split("\n").map((l) => l.trim());
    const i = lines.findIndex((l) => /^Transforms \(\d+\)$/.test(l));
    const count = Number(/\((\d+)\)/.exec(lines[i])[1]);
    frames = [];
    for (let k = i + 1; k < lines.length && frames.length < count; k++) {
      const l = lines[k];
      if (!l || /^(Settings|Editable|Preload|Show label|Label size|Axis scale|Line width|Line color|Enable preloading)/i.test(l)) continue;
      frames.push(l);
    }
    await tf.click();
  }
  return { text, errors, frames };
}

async function fullscreen(page, id, on) {
  const panel = page.locator(panelSelector(id));
  const button = panel.locator('header button[value="fullscreen"], header button[title*="ullscreen"]').first();
  if (on) {
    if ((await button.count()) === 0) return false;
    await button.click();
  } else {
    await page.keyboard.press("Escape");
    const again = page.locator(`${panelSelector(id)} header button[title*="xit"]`);
    if (await again.count()) await again.first().click();
  }
  await sleep(1200);
  return true;
}

// --- main ----------------------------------------------------------------------------------------
async function main() {
  const opts = parseArgs(process.argv.slice(2));
  let layout;
  let file;
  try {
    layout = readLayout(opts.layout);
  } catch (e) {
    fatal(`cannot read the layout ${opts.layout}: ${e.message}`);
  }
  try {
    file = readMcapSummary(opts.log);
  } catch (e) {
    fatal(`cannot read the log ${opts.log}: ${e.message}`);
  }
  if (!fs.existsSync(path.join(opts.web, "index.html"))) fatal(`no web build at ${opts.web}`);

  const report = new Report();
  windowSize = { width: opts.width, height: opts.height };
  const layoutTopics = [...new Set(layout.panels.flatMap((p) => p.topics))].sort();
  const panelsOf = (topic) => layout.panels.filter((p) => p.topics.includes(topic)).map((p) => p.id);
  const hasMessages = (t) => (file.topics.get(t)?.count ?? 0) > 0;

  // The time the panels are looked at: the first message of a jump topic the layout shows,
  // else of any jump topic in the log, else a quarter of the way through.
  const jumpTopics = layoutTopics.filter((t) => /\/jump$/.test(t));
  const firstOf = (ts) => ts.map((t) => file.topics.get(t)?.first).filter((x) => x !== undefined).sort((a, b) => (a < b ? -1 : 1))[0];
  let when = firstOf(jumpTopics.filter(hasMessages));
  let whenWhy = "1 ms after the first message on a jump topic of the layout";
  if (when !== undefined) when += 1_000_000n;
  if (when === undefined) {
    when = file.start + (file.end - file.start) / 4n;
    whenWhy = "a quarter of the way through (no jump topic of the layout has a message)";
  }
  if (opts.time !== undefined) {
    when = file.start + BigInt(Math.round(opts.time * 1e9));
    whenWhy = "--time";
  }

  const server = await startServer(opts);
  const base = `http://127.0.0.1:${server.address().port}`;
  const logUrl = `${base}/__viewer/log.mcap`;
  const layoutUrl = `${base}/__viewer/layout.json`;
  const url =
    `${base}/?ds=remote-file&ds.url=${encodeURIComponent(logUrl)}` +
    `&layoutUrl=${encodeURIComponent(layoutUrl)}`;

  console.log(`viewer-check: Lichtblick ${opts.web}`);
  console.log(`viewer-check: log ${opts.log} (${(file.size / 1048576).toFixed(1)} MiB, ${file.topics.size} channels, ${secs(file.start)} to ${secs(file.end)} s)`);
  console.log(`viewer-check: layout ${opts.layout} (${layout.panels.length} panels, ${layoutTopics.length} topics)`);
  console.log(`viewer-check: ${url}`);

  const browser = await chromium.launch({
    executablePath: opts.chromium,
    args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-dev-shm-usage"],
  });
  let lichtblickVersion = "?";
  try {
    lichtblickVersion = JSON.parse(fs.readFileSync(path.join(opts.web, "..", "..", "package.json"), "utf8")).version;
  } catch {}
  console.log(`viewer-check: Lichtblick ${lichtblickVersion}, Chromium ${browser.version()}`);
  const started = Date.now();
  const consoleErrors = new Map();
  const consoleWarnings = new Map();
  const pageErrors = [];
  const badRequests = [];
  const seenToasts = new Set();
  const bump = (m, k) => m.set(k, (m.get(k) ?? 0) + 1);
  try {
    const context = await browser.newContext({ viewport: { width: opts.width, height: opts.height } });
    const page = await context.newPage();
    const scratch = await context.newPage();
    page.on("console", (m) => {
      if (checkerActing) return;
      const text = m.text().replace(/\s+/g, " ").slice(0, 300);
      if (m.type() === "error") bump(consoleErrors, text);
      else if (m.type() === "warning") bump(consoleWarnings, text);
    });
    page.on("pageerror", (e) => pageErrors.push(String(e).slice(0, 300)));
    page.on("requestfailed", (r) => {
      const err = r.failure()?.errorText ?? "";
      // Lichtblick opens the log with a GET it aborts at once (BrowserHttpReader.open).
      if (err.includes("ERR_ABORTED") && r.url().startsWith(logUrl)) return;
      badRequests.push(`${r.url()}: ${err}`);
    });
    page.on("response", (r) => {
      if (r.status() >= 400) badRequests.push(`${r.url()}: HTTP ${r.status()}`);
    });

    const t0 = Date.now();
    await page.goto(url);
    const shown = layout.panels.filter((p) => p.inLayout);
    try {
      await page.waitForSelector('[data-testid="workspace-panels"]', { timeout: 90_000 });
      await page.waitForSelector(panelSelector(shown[0].id), { timeout: 90_000 });
    } catch {
      report.section("Load");
      report.fail("the layout's panels did not appear within 90 s");
    }
    const load = await waitLoaded(page, opts.wait * 1000);
    report.section("Load");
    if (load.loaded) report.ok(`the whole log loaded (playback bar 100 %) ${((Date.now() - t0) / 1000).toFixed(1)} s after opening the page`);
    else report.fail(`the log did not finish loading within ${opts.wait} s (progress ${JSON.stringify(load.last)})`);
    const ws = await rectOf(page.locator('[data-testid="workspace-panels"]'));
    await waitStill(page, ws, 20000);
    for (const t of await toasts(page)) seenToasts.add(t);
    const opened = await playbackTime(page);
    const shownTime = await seek(page, when);
    await waitStill(page, ws, 20000);
    report.ok(`opened at ${opened}; seeked to ${secs(when - file.start)} s into the log (${whenWhy}): Lichtblick shows ${shownTime}`);

    // Topics.
    report.section("Topics (the layout's, then the rest of the log's)");
    const names = [...new Set([...layoutTopics, ...file.topics.keys()])];
    const listed = await topicList(page, names);
    for (const t of layoutTopics) {
      const inFile = file.topics.get(t);
      const row = listed.get(t);
      const users = panelsOf(t).join(", ");
      if (!row) {
        const msg = `${t}: not in Lichtblick's topic list${inFile ? " (but in the log!)" : " (not in the log)"}; referenced by ${users}`;
        if (opts.allowMissing && !inFile) report.warn(msg);
        else report.fail(msg);
        continue;
      }
      if (inFile && row.schema && row.schema !== inFile.schema) {
        report.fail(`${t}: Lichtblick shows schema ${row.schema}, the log has ${inFile.schema}`);
      } else if (!hasMessages(t)) {
        report.warn(`${t}: listed (${row.schema}) but has no messages in this log; referenced by ${users}`);
      } else {
        report.ok(`${t}: ${row.schema}, ${inFile.count} messages (${secs(inFile.first - file.start)} to ${secs(inFile.last - file.start)} s)`);
      }
    }
    for (const [t, info] of file.topics) {
      if (layoutTopics.includes(t)) continue;
      if (!listed.get(t)) report.fail(`${t}: in the log (${info.schema}) but not in Lichtblick's topic list`);
      else report.ok(`${t}: ${info.schema}, ${info.count} messages (not referenced by the layout)`);
    }

    // Alerts (the data source's problems).
    report.section("Lichtblick alerts (data source problems)");
    const alerts = await alertList(page);
    if (alerts.length === 0) report.ok("none");
    for (const a of alerts) {
      const text = `${a.message}${a.details ? `: ${a.details.slice(0, 240)}` : ""}`;
      if (a.severity === "error") report.fail(`[error] ${text}`);
      else report.warn(`[${a.severity}] ${text}`);
    }

    // Panels.
    report.section("Panels");
    await closeLeftSidebar(page);
    await waitStill(page, ws, 10000);
    const facts = {};
    for (const p of layout.panels) {
      if (!p.inLayout) {
        report.warn(`${p.id}: in configById but not in the layout tree (not shown)`);
        continue;
      }
      const f = await panelFacts(page, p.id);
      facts[p.id] = f;
      if (!f.found) {
        report.fail(`${p.id}: not on the page`);
        continue;
      }
      const wanted = p.config.lichtblickPanelTitle ?? p.config.foxglovePanelTitle ?? p.config.title;
      if (typeof wanted === "string" && wanted && f.title !== wanted) {
        const key = p.config.lichtblickPanelTitle ? "lichtblickPanelTitle" : p.config.foxglovePanelTitle ? "foxglovePanelTitle" : "title";
        report.warn(`${p.id}: toolbar shows "${f.title}", not its ${key} "${wanted}" (Lichtblick reads lichtblickPanelTitle, Foxglove foxglovePanelTitle)`);
      }
      const placeholder = PLACEHOLDERS.map((re) => re.exec(f.text)?.[0]).find(Boolean);
      const dataBefore = p.topics.filter((t) => (file.topics.get(t)?.first ?? Infinity) <= when);
      if (placeholder) {
        const why = p.topics.length === 0
          ? "it references no topic"
          : dataBefore.length === 0
            ? `none of its topics (${p.topics.join(", ")}) has a message at or before ${secs(when - file.start)} s in this log`
            : undefined;
        if (why) report.warn(`${p.id}: shows "${placeholder.trim()}": ${why}`);
        else report.fail(`${p.id}: shows "${placeholder.trim()}" although ${dataBefore.join(", ")} has messages`);
      }
      if (p.type === "Plot") await checkPlot(page, scratch, p, f, report, hasMessages);
      else if (p.type === "3D" || p.type === "ThreeDeeRender") {
        await check3D(page, scratch, p, f, report);
        await closeLeftSidebar(page);
      } else if (!placeholder) {
        const shownText = f.text.replace(/\s+/g, " ").trim();
        if (shownText) report.ok(`${p.id}: shows ${shownText.slice(0, 160)}${shownText.length > 160 ? "…" : ""}`);
        else report.warn(`${p.id}: shows nothing readable`);
      }
      const logs = await panelLogs(page, p.id);
      const uniq = [...new Set(logs)];
      for (const l of uniq) {
        const n = logs.filter((x) => x === l).length;
        const msg = `${p.id}: panel log ${l}${n > 1 ? ` (x${n})` : ""}`;
        if (/^\[ERROR\]/.test(l)) report.fail(msg);
        else report.warn(msg);
      }
    }
    for (const t of await toasts(page)) seenToasts.add(t);

    // Screenshots.
    if (opts.out) {
      report.section("Screenshots");
      fs.mkdirSync(opts.out, { recursive: true });
      const shot = async (name, clip) => {
        const file = path.join(opts.out, name);
        await page.screenshot({ path: file, clip, animations: "disabled" });
        const kb = (fs.statSync(file).size / 1024).toFixed(0);
        report.ok(`${file} (${Math.round(clip.width)}x${Math.round(clip.height)}, ${kb} KiB)`);
      };
      await page.mouse.move(1, 1);
      await shot("viewer-layout.png", { x: 0, y: 0, width: opts.width, height: opts.height });
      const groups = [
        ["viewer-plots.png", shown.filter((p) => p.type === "Plot").map((p) => p.id)],
        ["viewer-3d.png", shown.filter((p) => p.type === "3D" || p.type === "ThreeDeeRender").map((p) => p.id)],
        ["viewer-jumps.png", shown.filter((p) => p.topics.some((t) => /\/jump$/.test(t))).map((p) => p.id)],
      ];
      for (const [name, ids] of groups) {
        if (ids.length === 0) {
          report.warn(`${name}: no panel of the layout to show`);
          continue;
        }
        await page.setViewportSize({ width: opts.width, height: opts.height });
        await sleep(800);
        if (ids.length === 1) {
          await fullscreen(page, ids[0], true);
          await page.mouse.move(1, 1);
          const b = await rectOf(page.locator(panelSelector(ids[0])));
          // Inside the selection outline Lichtblick draws round a selected panel.
          const r = { x: b.x + 4, y: b.y + 4, width: b.width - 8, height: b.height - 8 };
          await waitStill(page, r, 15000);
          await shot(name, r);
          await fullscreen(page, ids[0], false);
        } else {
          // Grow the window until the panels' union is about 1280x800, then clip to it.
          const wsNow = await rectOf(page.locator('[data-testid="workspace-panels"]'));
          const u = union(await Promise.all(ids.map((id) => rectOf(page.locator(panelSelector(id))))));
          const fw = u.width / wsNow.width;
          const fh = u.height / wsNow.height;
          const width = Math.round(opts.width / fw + (opts.width - wsNow.width));
          const height = Math.round(opts.height / fh + (opts.height - wsNow.height));
          await page.setViewportSize({ width: Math.min(width, 4000), height: Math.min(height, 3000) });
          await sleep(1500);
          await page.mouse.move(1, 1);
          const u2 = union(await Promise.all(ids.map((id) => rectOf(page.locator(panelSelector(id))))));
          await waitStill(page, u2, 20000);
          await shot(name, u2);
        }
      }
      await page.setViewportSize({ width: opts.width, height: opts.height });
    }

    // Console, page errors, requests, toasts.
    report.section("Browser console and network");
    for (const e of pageErrors) report.fail(`page error: ${e}`);
    for (const [e, n] of consoleErrors) report.fail(`console error: ${e}${n > 1 ? ` (x${n})` : ""}`);
    for (const [w, n] of consoleWarnings) report.warn(`console warning: ${w}${n > 1 ? ` (x${n})` : ""}`);
    for (const r of badRequests) report.fail(`request failed: ${r}`);
    for (const t of seenToasts) report.fail(`notification: ${t}`);
    if (!pageErrors.length && !consoleErrors.size && !consoleWarnings.size && !badRequests.length && !seenToasts.size) report.ok("clean");
  } finally {
    await browser.close();
    server.close();
  }

  console.log(report.lines.join("\n"));
  console.log("");
  console.log(`viewer-check: ${report.failures.length} failure(s), ${report.warnings.length} warning(s) (${((Date.now() - started) / 1000).toFixed(0)} s in the browser)`);
  process.exitCode = report.failures.length ? 1 : 0;
}

// The values a Plot panel's legend shows for its series at the current playback time: its
// "Show values" legend setting is switched on in the page (not in the layout file), read, and
// switched off again. An empty value: Lichtblick has no value for that message path there.
async function legendValues(page, p) {
  const panel = page.locator(panelSelector(p.id));
  await panel.locator('header button[title="Settings"]').click();
  await sleep(700);
  const sidebar = page.locator('[data-testid="sidebar-left"]');
  const toggle = (on) =>
    sidebar.locator(`[data-testid="FieldEditor"]:has([title="Show values"]) + div button[value="${on}"]`).first();
  if ((await toggle(true).count()) === 0) return undefined;
  checkerActing = true;
  await toggle(true).click();
  await page.mouse.move(1, 1);
  await sleep(1200);
  const values = await panel.locator('[data-testid="plot-legend-row-path-label"]').evaluateAll((labels) =>
    labels.map((l) => {
      const cell = l.parentElement?.nextElementSibling;
      return cell && /plotValue/.test(cell.className) ? (cell.textContent ?? "").trim() : "";
    }),
  );
  await toggle(false).click();
  await sleep(600);
  checkerActing = false;
  await closeLeftSidebar(page);
  return values;
}

// Every enabled series of a Plot panel whose topic has messages is drawn: its legend colour,
// an antialiased blend of it, or its darker point colour is in the plot's pixels outside the
// floating legend; a series not seen is looked at alone (the other series hidden) before it
// fails. The legend's values at the playback time are reported, and say whether Lichtblick
// resolves the path at all.
async function checkPlot(page, scratch, p, f, report, hasMessages) {
  const enabled = p.series.filter((s) => s.enabled);
  if (f.legend.length < p.series.length) {
    report.fail(`${p.id}: legend has ${f.legend.length} rows for ${p.series.length} series`);
  }
  const canvas = f.canvases[0];
  if (!canvas || canvas.width < 10) {
    report.fail(`${p.id}: no plot canvas`);
    return;
  }
  const mask = f.legendBox
    ? [{ x: f.legendBox.x - canvas.x - 2, y: f.legendBox.y - canvas.y - 2, width: f.legendBox.width + 4, height: f.legendBox.height + 4 }]
    : [];
  if (f.legendBox && p.config.legendDisplay !== "top" && p.config.legendDisplay !== "left") {
    const lb = f.legendBox;
    const w = Math.max(0, Math.min(lb.x + lb.width, canvas.x + canvas.width) - Math.max(lb.x, canvas.x));
    const h = Math.max(0, Math.min(lb.y + lb.height, canvas.y + canvas.height) - Math.max(lb.y, canvas.y));
    const share = (w * h) / (canvas.width * canvas.height);
    if (share > 0.15) report.warn(`${p.id}: the floating legend covers ${(share * 100).toFixed(0)} % of the plot at ${windowSize.width}x${windowSize.height} (legendDisplay "floating")`);
  }
  // Lines are drawn in the series colour, points (sparse series) in it darkened by 30 % (HSL).
  const colours = f.legend.map((l) => l.color ?? "");
  const darks = colours.map(darken);
  const count = async (png) => {
    const { counts, bg } = await countColours(scratch, png, [...colours, ...darks], mask);
    return { counts: colours.map((_, i) => counts[i] + counts[i + colours.length]), bg };
  };
  const png = await page.screenshot({ clip: canvas, animations: "disabled" });
  const { counts, bg } = await count(png);
  if (process.env.VIEWER_CHECK_DEBUG) {
    fs.writeFileSync(path.join(process.env.VIEWER_CHECK_DEBUG, `${p.id.replace(/\W/g, "_")}.png`), png);
    console.error(`debug ${p.id}: canvas ${JSON.stringify(canvas)} mask ${JSON.stringify(mask)} bg ${bg} colours ${JSON.stringify(colours)} ${JSON.stringify(darks)} counts ${counts}`);
  }
  const drawn = [];
  const missing = [];
  const absent = [];
  for (const s of enabled) {
    const row = f.legend[s.index];
    if (row?.error) report.fail(`${p.id}: series ${s.label} (${s.value}) has an error mark in the legend`);
    if (!hasMessages(s.topic)) {
      absent.push(s);
      continue;
    }
    if ((counts[s.index] ?? 0) >= 15) drawn.push(s);
    else missing.push(s);
  }
  // Look at each series that seems missing alone: hide the others (legend checkboxes, in the
  // page only), count, restore.
  const boxes = page.locator(`${panelSelector(p.id)} [title="Toggle visibility"] input`);
  for (const s of missing.slice()) {
    checkerActing = true;
    const others = enabled.filter((o) => o !== s);
    for (const o of others) await boxes.nth(o.index).click();
    await page.mouse.move(1, 1);
    await sleep(600);
    const alone = await waitStill(page, canvas, 8000);
    const c = (await count(alone)).counts[s.index] ?? 0;
    for (const o of others) await boxes.nth(o.index).click();
    await page.mouse.move(1, 1);
    await sleep(800);
    checkerActing = false;
    if (c >= 15) {
      missing.splice(missing.indexOf(s), 1);
      drawn.push(s);
      report.note(`${p.id}: ${s.label} is drawn under another series (seen alone)`);
    }
  }
  const values = (await legendValues(page, p)) ?? [];
  const fmt = (v) => (v !== "" && Number.isFinite(Number(v)) ? String(Number(Number(v).toPrecision(4))) : v);
  const valueOf = (s) => (values[s.index] ? ` = ${fmt(values[s.index])}` : "");
  for (const s of missing) {
    const v = values[s.index];
    if (v) report.fail(`${p.id}: series ${s.label} (${s.value}) not drawn, though the legend shows ${fmt(v)} for it`);
    else report.fail(`${p.id}: series ${s.label} (${s.value}) not drawn and without a value: ${s.topic} has messages, the path gives nothing (field absent from the messages, or not in the schema)`);
  }
  for (const s of absent) report.warn(`${p.id}: series ${s.label} (${s.value}) has no data: ${s.topic} has no messages in this log`);
  if (drawn.length) {
    drawn.sort((a, b) => a.index - b.index);
    report.ok(`${p.id}: ${drawn.length}/${enabled.length} series drawn: ${drawn.map((s) => `${s.label}${valueOf(s)}`).join(", ")}`);
  } else if (missing.length === 0) report.warn(`${p.id}: nothing to draw in this log`);
}

// tinycolor's darken(30): HSL lightness minus 0.3.
function darken(css) {
  const m = String(css).match(/\d+(\.\d+)?/g);
  if (!m || m.length < 3) return "";
  let [r, g, b] = m.slice(0, 3).map((x) => Number(x) / 255);
  const max = Math.max(r, g, b);
  const min = Math.min(r, g, b);
  let h = 0;
  let sat = 0;
  let l = (max + min) / 2;
  if (max !== min) {
    const d = max - min;
    sat = l > 0.5 ? d / (2 - max - min) : d / (max + min);
    h = max === r ? (g - b) / d + (g < b ? 6 : 0) : max === g ? (b - r) / d + 2 : (r - g) / d + 4;
    h /= 6;
  }
  l = Math.max(0, l - 0.3);
  const hue = (p, q, t) => {
    if (t < 0) t += 1;
    if (t > 1) t -= 1;
    if (t < 1 / 6) return p + (q - p) * 6 * t;
    if (t < 1 / 2) return q;
    if (t < 2 / 3) return p + (q - p) * (2 / 3 - t) * 6;
    return p;
  };
  if (sat === 0) [r, g, b] = [l, l, l];
  else {
    const q = l < 0.5 ? l * (1 + sat) : l + sat - l * sat;
    const p = 2 * l - q;
    [r, g, b] = [hue(p, q, h + 1 / 3), hue(p, q, h), hue(p, q, h - 1 / 3)];
  }
  return `rgb(${Math.round(r * 255)}, ${Math.round(g * 255)}, ${Math.round(b * 255)})`;
}

// The 3D panel: its settings tree has no errors, its follow frame is among the frames it
// knows, and frame axes (red X) are drawn.
async function check3D(page, scratch, p, f, report) {
  const settings = await panelSettings(page, p.id);
  if (!settings) {
    report.fail(`${p.id}: no settings button`);
    return;
  }
  for (const e of settings.errors) report.fail(`${p.id}: settings error: ${e}`);
  if (settings.errors.length === 0) report.ok(`${p.id}: no error in its settings tree`);
  const follow = p.config.followTf;
  if (settings.frames) {
    report.ok(`${p.id}: frames ${settings.frames.join(", ")}`);
    if (follow && !settings.frames.some((fr) => fr === follow || fr.startsWith(`${follow} `))) {
      report.fail(`${p.id}: follow frame ${follow} is not among its frames`);
    }
  } else report.fail(`${p.id}: no Transforms node in its settings (no frames)`);
  for (const t of Object.keys(p.config.topics ?? {})) {
    if (!settings.text.includes(t)) report.warn(`${p.id}: ${t} (in its config) is not in its topic list`);
  }
  await sleep(300);
  const canvas = (await panelFacts(page, p.id)).canvases[0];
  if (canvas) {
    const png = await page.screenshot({ clip: canvas, animations: "disabled" });
    const { red, green } = await countColours(scratch, png, [], []);
    if (red >= 10 && green >= 10) report.ok(`${p.id}: frame axes drawn (${red} red, ${green} green pixels)`);
    else report.fail(`${p.id}: no frame axes drawn (${red} red X, ${green} green Y axis pixels in the canvas)`);
  } else report.fail(`${p.id}: no canvas`);
}

if (import.meta.url === `file://${process.argv[1]}`) {
  main().catch((e) => {
    console.error(`viewer-check: ${e.stack ?? e}`);
    process.exit(2);
  });
}
