#!/usr/bin/env bash
# Installs the Debian packages given (`apt-install.sh WHY PACKAGE...`): with apt-get as root,
# or else says what to install and fails. WHY is what needs them, for the message. Callers run
# it only when a command they need is missing, so a ready machine runs nothing here.
set -euo pipefail
why=$1
shift
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@" >/dev/null
else
  echo "$why needs: apt-get install $*" >&2
  exit 1
fi
