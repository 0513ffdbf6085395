#!/bin/sh
# Make sure system programs the tests or the book need are there: `tools/sysdeps.sh chromium npm`.
# Missing ones are installed with apt-get where that works (root on Debian or Ubuntu);
# elsewhere the script stops with one line per program saying what to install.
set -u
missing=""
for prog in "$@"; do
    case "$prog" in
        chromium) command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 \
                      || missing="$missing chromium" ;;
        npm) command -v npm >/dev/null 2>&1 || missing="$missing npm" ;;
        *) echo "tools/sysdeps.sh: unknown program '$prog' (known: chromium, npm)" >&2; exit 2 ;;
    esac
done
[ -z "$missing" ] && exit 0

if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get update -q && apt-get install -y -q $missing && exit 0
    echo "tools/sysdeps.sh: apt-get could not install:$missing" >&2
    exit 1
fi

for prog in $missing; do
    case "$prog" in
        chromium) echo "missing chromium (headless browser test): install it with" \
                       "'sudo apt-get install chromium' on Debian/Ubuntu," \
                       "'sudo dnf install chromium' on Fedora, 'brew install --cask chromium' on macOS" >&2 ;;
        npm) echo "missing npm (fetches MathJax for the offline book): install it with" \
                  "'sudo apt-get install npm' on Debian/Ubuntu, 'sudo dnf install nodejs-npm' on" \
                  "Fedora, 'brew install node' on macOS" >&2 ;;
    esac
done
exit 1
