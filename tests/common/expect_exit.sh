#!/usr/bin/env bash
# Runs a command and passes when it exits with CODE and its output contains TEXT.
#   expect_exit.sh CODE TEXT COMMAND [ARG...]
code=$1 text=$2
shift 2
out=$("$@" 2>&1)
rc=$?
echo "$out"
if [ "$rc" -ne "$code" ]; then echo "expected exit $code, got $rc" >&2; exit 1; fi
if ! grep -qF -- "$text" <<<"$out"; then echo "expected the output to contain: $text" >&2; exit 1; fi
