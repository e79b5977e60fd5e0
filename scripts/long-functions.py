#!/usr/bin/env python3
"""Lists the functions longer than N lines (default 100) in the sources outside the tests.

A heuristic, not a parser: a definition starts at column 0 with a parenthesis and its body is
followed by brace counting (methods defined inside classes are not seen). Exits 1 when any is
found (the test command's style stage runs it). Usage:
  scripts/long-functions.py [N]
"""
import glob
import re
import sys

LIMIT = int(sys.argv[1]) if len(sys.argv) > 1 else 100
res=[]
for f in glob.glob('**/*.cc',recursive=True):
    if f.startswith('build') or '_test' in f or f.startswith('tools') or 'node_modules' in f: continue
    lines=open(f,errors='ignore').read().split('\n')
    i=0
    while i<len(lines):
        l=lines[i]
        # function start heuristic: line at column 0 not starting with comment/#/namespace/}, ends with '{' and contains '('
        if re.match(r'^[A-Za-z].*\(.*',l) and not l.startswith(('namespace','struct','class','enum','using','static_assert','template')) :
            # find opening brace on this or next lines
            j=i
            while j<len(lines) and '{' not in lines[j] and ';' not in lines[j]: j+=1
            if j<len(lines) and '{' in lines[j] and ';' not in lines[j].split('{')[0]:
                depth=0;k=j
                while k<len(lines):
                    depth+=lines[k].count('{')-lines[k].count('}')
                    if depth<=0: break
                    k+=1
                n=k-i+1
                if n > LIMIT: res.append((n,f,i+1,l[:70]))
                i=k
        # methods inside classes (indented 2) 
        i+=1
for n, f, line, head in sorted(res, reverse=True):
    print(f'{n:5d}  {f}:{line}  {head}')
if res:
    print(f'{len(res)} function(s) over {LIMIT} lines: split them into functions of one job each')
    sys.exit(1)
