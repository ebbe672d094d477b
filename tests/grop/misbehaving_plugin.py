#!/usr/bin/env python3
"""An exec plugin that misbehaves on purpose, for the tests of grop's exec method.

Usage: misbehaving_plugin.py MODE [EVERY]
On every pair whose number (the digits of its id) is divisible by EVERY (default 1, i.e. all):
  crash     exit with status 3 without answering
  hang      sleep far past any time limit
  garbage   print a line that is not JSON
  short     answer an R with 6 entries
  badstatus answer status "maybe"
  debug     print a stray line on stdout before the right answer
At startup: noready (a wrong first line), dieearly (exit before the ready line).
Other pairs get the identity rotation with score 1. Startup note on stderr.
"""
import json
import re
import sys
import time

mode = sys.argv[1]
every = int(sys.argv[2]) if len(sys.argv) > 2 else 1
print(f"misbehaving plugin started in mode {mode}", file=sys.stderr, flush=True)
if mode == "noready":
    print("hello", flush=True)
if mode == "dieearly":
    sys.exit(4)
print(json.dumps({"ready": True}), flush=True)
for line in sys.stdin:
    req = json.loads(line)
    n = int(re.sub(r"\D", "", req["pair_id"]) or 0)
    ok = {"pair_id": req["pair_id"], "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "score": 1.0}
    if n % every == 0:
        if mode == "crash":
            print(f"crashing on {req['pair_id']}", file=sys.stderr, flush=True)
            sys.exit(3)
        if mode == "hang":
            time.sleep(3600)
        if mode == "garbage":
            print("this is not json", flush=True)
            continue
        if mode == "short":
            ok["R"] = [1, 0, 0, 0, 1, 0]
        if mode == "badstatus":
            ok["status"] = "maybe"
        if mode == "debug":
            print("debug: working", flush=True)
    print(json.dumps(ok), flush=True)
