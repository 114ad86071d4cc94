#!/usr/bin/env bash
# Open a `hybrid run` MCAP log with our Foxglove layout in a real viewer and check what it shows.
#
#   scripts/viewer-check.sh [LOG.mcap] [--lichtblick DIR] [--out DIR] [--layout FILE]
#                           [--wait SECONDS] [--time SECONDS] [--allow-missing]
#                           [--no-screenshots] [--build-only]
#
# The viewer is Lichtblick (https://github.com/lichtblick-suite/lichtblick, MPL-2.0, the fork of
# Foxglove Studio that reads the same layouts and MCAP files), its web app built with its own
# build, served on 127.0.0.1 (a free port) together with the log and the layout, and opened in
# headless Chromium (Debian's `chromium`) driven by npm `playwright-core` (scripts/viewer/).
# The page is `/?ds=remote-file&ds.url=<log>&layoutUrl=<layout>`, exactly what a user gets
# from Lichtblick's "Open URL".
#
# The log is opened at its start; once the playback bar shows it all loaded, playback is moved
# (typed into the time field) to 1 ms after the first message on a jump topic the layout shows,
# else a quarter of the way through, or to --time SECONDS from the start.
#
# What is checked, in the page (scripts/viewer/check.mjs prints a report; exit status 1 on a
# failure, 2 on a usage or setup error; warnings are listed and do not fail):
#   - every topic the layout references (any message path or `topics` key under `configById`,
#     read from the layout JSON: nothing about our topics is hard-coded) is in the topic list
#     Lichtblick shows for the data source, with the log's schema (a topic the log lacks fails;
#     with --allow-missing it is a warning), and every channel of the log is listed. The log's
#     own summary (channels, counts, message times) is read directly from the MCAP file;
#   - every panel of the layout is on the page, without a placeholder ("Waiting for next
#     message…", "No data", "Unknown panel type", the error boundary) unless none of its topics
#     has a message yet (a warning); its toolbar shows the title the config gives;
#   - Plot panels: every enabled series whose topic has messages is drawn (its legend colour,
#     or an antialiased blend of it, in the plot canvas outside the floating legend; a series
#     not seen is looked at alone, the other series hidden, before it fails);
#   - 3D panels: no error in the settings tree, the follow frame is among its frames
#     (listed), frame axes are drawn (red and green pixels);
#   - panel logs (toolbar "Show logs"), Lichtblick's alerts (the data source's problems, left
#     sidebar "Alerts"), notification toasts, page errors, console errors and warnings and
#     failed requests: errors fail, warnings are listed.
# Screenshots go to --out (default docs/images): viewer-layout.png (the whole window,
# 1280x800), viewer-plots.png (the window grown until the Plot panels fill about 1280x800,
# clipped to them), viewer-3d.png and viewer-jumps.png (the 3D panel and the panel showing a
# `/…/jump` topic, each full-screen in a 1280x800 window); optipng -o2 runs on them when
# installed.
#
# Without LOG, one is made each time: `hybrid run yaw180_noise -o target/viewer/yaw180_noise.mcap`
# (cargo run --release: builds the CLI when the tree changed). --layout defaults to
# foxglove/hybrid-attitude-layout.json; --lichtblick to ../lichtblick next to the repository
# (or $LICHTBLICK_DIR).
#
# Lichtblick is built when DIR has no web build (DIR/web/.webpack/index.html); this is NOT in
# CI. Measured on 2026-12-22 (2 cores, 24 GiB, other agents compiling at the same time):
# checkout of v1.28.1 108 MB (plus .git 81 MB); `yarn install` 297 s; `yarn web:build:prod`
# 313 s (about 10 min in all); on an idle machine (another session, the same day) 74 s and 92 s;
# DIR afterwards 1.7 to 1.8 GB
# (node_modules 1.2 GB, .yarn/cache 248 MB, web/.webpack 170 MB with source maps).
# When DIR does not exist it is cloned (git clone --depth 1 --branch $LICHTBLICK_REF
# $LICHTBLICK_REPO: v1.28.1 from GitHub); the build changes DIR's package.json and yarn.lock
# and adds patches/lichtblick-tsconfig-ignore-deprecations.patch and .viewer-check-build.txt.
# A check run took 3 to 6 minutes here (the log loads in 12 to 56 s with swiftshader WebGL;
# looking at overlapping plot series one by one takes most of the rest).
# The build steps (see build_lichtblick below):
#   1. yarn 4.17.0 (the version Lichtblick's packageManager names) from scripts/viewer's
#      node_modules (npm @yarnpkg/cli-dist; corepack is not needed), run with YARN_IGNORE_PATH=1
#      (the repository's .yarn/yarn-wrapper.js insists on corepack), NODE_OPTIONS=
#      --max-old-space-size=6144 and YARN_NPM_REGISTRY_SERVER = npm's registry.
#   2. packages whose locked version the registry does not serve are pinned in package.json
#      `resolutions` to one it serves (@lichtblick/eslint-plugin, @lichtblick/rosbag2,
#      @lichtblick/rosbag2-web, @lichtblick/tsconfig, flatbuffers_reflection; one registry
#      look-up each). @lichtblick/tsconfig 1.0.0 says `moduleResolution: node`, which the
#      TypeScript 6 that Lichtblick pins rejects (TS5107): a yarn patch adds
#      `"ignoreDeprecations": "6.0"` to its base.json.
#   3. `yarn install`, then `yarn web:build:prod` (output in web/.webpack).
#
# Needs: node >= 20 and npm, chromium (apt-get install chromium), cargo for the default log.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VIEWER="$REPO/scripts/viewer"
LICHTBLICK_DIR="${LICHTBLICK_DIR:-$(dirname "$REPO")/lichtblick}"
LICHTBLICK_REPO="${LICHTBLICK_REPO:-https://github.com/lichtblick-suite/lichtblick.git}"
LICHTBLICK_REF="${LICHTBLICK_REF:-v1.28.1}"
OUT="$REPO/docs/images"
LAYOUT="$REPO/foxglove/hybrid-attitude-layout.json"
LOG=""
WAIT=""
TIME=""
ALLOW_MISSING=0
BUILD_ONLY=0
SHOTS=1

usage() { sed -n '4,6p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --lichtblick) LICHTBLICK_DIR="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --layout) LAYOUT="$2"; shift 2 ;;
    --wait) WAIT="$2"; shift 2 ;;
    --time) TIME="$2"; shift 2 ;;
    --allow-missing) ALLOW_MISSING=1; shift ;;
    --build-only) BUILD_ONLY=1; shift ;;
    --no-screenshots) SHOTS=0; shift ;;
    -h|--help) usage ;;
    -*) echo "viewer-check: unknown option $1" >&2; usage ;;
    *) [ -z "$LOG" ] || usage; LOG="$1"; shift ;;
  esac
done
abspath() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
LICHTBLICK_DIR="$(abspath "$LICHTBLICK_DIR")"
OUT="$(abspath "$OUT")"
LAYOUT="$(abspath "$LAYOUT")"
[ -z "$LOG" ] || LOG="$(abspath "$LOG")"

say() { echo "viewer-check: $*" >&2; }
die() { say "$*"; exit 2; }
command -v node >/dev/null || die "node (>= 20) is needed"
command -v npm >/dev/null || die "npm is needed"
[ -f "$LAYOUT" ] || die "no layout $LAYOUT"

# scripts/viewer's own packages: playwright-core and yarn (lockfile pinned).
if [ ! -d "$VIEWER/node_modules/playwright-core" ] || [ ! -x "$VIEWER/node_modules/.bin/yarn" ]; then
  say "installing scripts/viewer packages (npm ci)"
  (cd "$VIEWER" && npm ci --no-audit --no-fund >&2)
fi
YARN="$VIEWER/node_modules/.bin/yarn"

# --- Lichtblick's web build -------------------------------------------------------------------
pin_unserved_versions() {
  # For each package, the version Lichtblick's yarn.lock locks and the one served here that
  # replaces it when the registry does not serve the locked one.
  local registry="$1" changed=0 pkg fallback locked
  while read -r pkg fallback; do
    locked="$(grep -A2 "^\"$pkg@npm:" yarn.lock | sed -n 's/^  version: //p' | head -1)"
    [ -n "$locked" ] || continue
    if [ -n "$(npm view --registry "$registry" "$pkg@$locked" version 2>/dev/null)" ]; then
      continue
    fi
    say "  $pkg@$locked is not served by $registry: resolution $fallback"
    local spec="$fallback"
    if [ "$pkg" = "@lichtblick/tsconfig" ] && [ "$fallback" = "1.0.0" ]; then
      write_tsconfig_patch
      spec="patch:@lichtblick/tsconfig@npm%3A1.0.0#./patches/lichtblick-tsconfig-ignore-deprecations.patch"
    fi
    PKG="$pkg" SPEC="$spec" node -e '
      const fs = require("fs");
      const p = JSON.parse(fs.readFileSync("package.json", "utf8"));
      p.resolutions = { ...(p.resolutions || {}), [process.env.PKG]: process.env.SPEC };
      fs.writeFileSync("package.json", JSON.stringify(p, null, 2) + "\n");'
    changed=1
  done <<'EOF'
@lichtblick/eslint-plugin 1.0.4
@lichtblick/rosbag2 1.0.0
@lichtblick/rosbag2-web 1.0.0
@lichtblick/tsconfig 1.0.0
flatbuffers_reflection 0.0.7
EOF
  [ "$changed" = 0 ] || say "  package.json resolutions: $(node -p 'JSON.stringify(require("./package.json").resolutions)')"
}

write_tsconfig_patch() {
  mkdir -p patches
  cat > patches/lichtblick-tsconfig-ignore-deprecations.patch <<'EOF'
diff --git a/base.json b/base.json
--- a/base.json
+++ b/base.json
@@ -8,6 +8,7 @@
     "target": "es2022",
     "lib": ["es2022"],
     "moduleResolution": "node",
+    "ignoreDeprecations": "6.0",
     "esModuleInterop": true,
     "importHelpers": true,
 
EOF
}

build_lichtblick() {
  local t0 t1 t2 registry
  if [ ! -f "$LICHTBLICK_DIR/package.json" ]; then
    say "cloning $LICHTBLICK_REPO ($LICHTBLICK_REF) into $LICHTBLICK_DIR"
    git clone --depth 1 --branch "$LICHTBLICK_REF" "$LICHTBLICK_REPO" "$LICHTBLICK_DIR" >&2
  fi
  cd "$LICHTBLICK_DIR"
  grep -q '"web:build:prod"' package.json || die "$LICHTBLICK_DIR is not a Lichtblick checkout"
  registry="$(npm config get registry)"
  export YARN_IGNORE_PATH=1 YARN_NPM_REGISTRY_SERVER="$registry" YARN_ENABLE_IMMUTABLE_INSTALLS=false
  export YARN_ENABLE_TELEMETRY=0 YARN_ENABLE_PROGRESS_BARS=false
  export NODE_OPTIONS="--max-old-space-size=6144"
  export ELECTRON_SKIP_BINARY_DOWNLOAD=1 PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 PUPPETEER_SKIP_DOWNLOAD=1
  say "building Lichtblick in $LICHTBLICK_DIR (yarn $("$YARN" --version), registry $registry)"
  say "  checkout: $(du -sh --exclude=node_modules . | cut -f1)"
  pin_unserved_versions "$registry"
  t0=$(date +%s)
  "$YARN" install >&2
  t1=$(date +%s)
  # webpack --progress prints a line per step: keep the rest.
  "$YARN" web:build:prod 2>&1 | grep -v '\[webpack\.Progress\]' >&2
  t2=$(date +%s)
  [ -f web/.webpack/index.html ] || die "the build left no web/.webpack/index.html"
  {
    echo "built $(date -u +%FT%TZ) from $(git describe --tags --always 2>/dev/null || echo '?')"
    echo "yarn install: $((t1 - t0)) s; yarn web:build:prod: $((t2 - t1)) s"
    echo "disk: $(du -sh . | cut -f1) in all, node_modules $(du -sh node_modules | cut -f1), web/.webpack $(du -sh web/.webpack | cut -f1)"
  } | tee .viewer-check-build.txt | sed 's/^/viewer-check:   /' >&2
  cd "$REPO"
}

if [ ! -f "$LICHTBLICK_DIR/web/.webpack/index.html" ]; then
  build_lichtblick
fi
[ "$BUILD_ONLY" = 0 ] || exit 0

# --- the browser and the log ------------------------------------------------------------------
CHROMIUM="${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}"
[ -n "$CHROMIUM" ] || die "no chromium: apt-get update && apt-get install chromium (or set CHROMIUM)"

if [ -z "$LOG" ]; then
  # Made afresh each time, so that it is the log the writer in this tree writes.
  LOG="$REPO/target/viewer/yaw180_noise.mcap"
  say "making a log: hybrid run yaw180_noise -o target/viewer/yaw180_noise.mcap"
  mkdir -p "$(dirname "$LOG")"
  (cd "$REPO" && cargo run --release -q -p hybrid-cli -- run yaw180_noise -q -o "$LOG" >&2)
fi
[ -f "$LOG" ] || die "no log $LOG"

args=(--web "$LICHTBLICK_DIR/web/.webpack" --log "$LOG" --layout "$LAYOUT" --chromium "$CHROMIUM")
[ "$SHOTS" = 0 ] || args+=(--out "$OUT")
[ -z "$WAIT" ] || args+=(--wait "$WAIT")
[ -z "$TIME" ] || args+=(--time "$TIME")
[ "$ALLOW_MISSING" = 0 ] || args+=(--allow-missing)
status=0
node "$VIEWER/check.mjs" "${args[@]}" || status=$?
if [ "$SHOTS" = 1 ] && command -v optipng >/dev/null; then
  for f in "$OUT"/viewer-layout.png "$OUT"/viewer-plots.png "$OUT"/viewer-3d.png "$OUT"/viewer-jumps.png; do
    [ -f "$f" ] && optipng -quiet -o2 "$f" || true
  done
fi
exit "$status"
