#!/usr/bin/env bash
# Make sure a headless Chromium is there for the browser tests of the HTML pages: Debian's
# `chromium` package, installed by name from the package registry when missing and this is
# root on a Debian-like machine (as on CI). Prints where it is; exits 1 if there is none.
set -euo pipefail
for exe in chromium chromium-browser; do
  if command -v "$exe" >/dev/null 2>&1; then command -v "$exe"; exit 0; fi
done
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing Debian's chromium for the browser tests (about a minute)..." >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null && apt-get install -y -qq chromium >/dev/null 2>&1
  command -v chromium && exit 0
fi
echo "no chromium: the browser tests will be skipped (install Debian's chromium package to run them)" >&2
exit 1
