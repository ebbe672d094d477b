#!/usr/bin/env python3
"""An exec plugin that misbehaves on purpose, for the tests of grop's exec method.

Usage: misbehaving_plugin.py MODE [EVERY]
       misbehaving_plugin.py @FILE   (MODE and EVERY read from FILE at each start, so that a test
                                      can change them between a run and its --resume, whose
                                      command line must stay the same)
On every pair whose number (the digits of its id) is divisible by EVERY (default 1, i.e. all):
  crash     exit with status 3 without answering
  hang      sleep far past any time limit
  garbage   print a line that is not JSON
  short     answer an R with 6 entries
  badstatus answer status "maybe"
  debug     print a stray line on stdout before the right answer
On every pair whose number is EVERY or more:
  hangfrom  sleep far past any time limit (never answer)
At startup: noready (a wrong first line), dieearly (exit before the ready line), slowready (sleep
far past any startup timeout before the ready line), deaf (shrink its stdin pipe to one page,
answer pairs p00000 to p{EVERY-1} at once, in order, without ever reading a request, then sleep:
grop's requests fill the pipe and its write blocks).
Any other mode (e.g. "ok") behaves.
Other pairs get the identity rotation with score 1. Startup note on stderr.
"""
import json
import re
import sys
import time

args = sys.argv[1:]
if args[0].startswith("@"):
    with open(args[0][1:]) as f:
        args = f.read().split()
mode = args[0]
every = int(args[1]) if len(args) > 1 else 1
print(f"misbehaving plugin started in mode {mode}", file=sys.stderr, flush=True)
if mode == "noready":
    print("hello", flush=True)
if mode == "dieearly":
    sys.exit(4)
if mode == "slowready":
    time.sleep(3600)
print(json.dumps({"ready": True}), flush=True)
if mode == "deaf":
    import fcntl
    fcntl.fcntl(0, 1031, 4096)  # F_SETPIPE_SZ (Linux): the smallest pipe, one page
    for i in range(every):
        pid = f"p{i:05d}"
        print(json.dumps({"pair_id": pid, "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "score": 1.0}),
              flush=True)
    time.sleep(3600)
for line in sys.stdin:
    req = json.loads(line)
    n = int(re.sub(r"\D", "", req["pair_id"]) or 0)
    ok = {"pair_id": req["pair_id"], "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "score": 1.0}
    if mode == "hangfrom" and n >= every:
        time.sleep(3600)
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
