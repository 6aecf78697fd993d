#!/usr/bin/env bash
# Rebuild planner/app/view_assets/three.min.js from the npm registry's three.js (the versions
# pinned in package.json and package-lock.json), and copy three.js's licence beside it.
# Needs node and npm; the result is committed, so neither is needed to use hyperjump.
set -euo pipefail
cd "$(dirname "$0")"
npm ci --no-audit --no-fund --loglevel=error
npm run --silent build
cp node_modules/three/LICENSE ../../planner/app/view_assets/three.LICENSE
echo "three.js $(node -p "JSON.parse(require('fs').readFileSync('node_modules/three/package.json')).version") -> planner/app/view_assets/three.min.js ($(wc -c < ../../planner/app/view_assets/three.min.js) bytes)"
