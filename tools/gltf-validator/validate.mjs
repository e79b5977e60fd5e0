#!/usr/bin/env node
// Validates glTF / GLB files with the Khronos glTF validator (the npm package gltf-validator).
//
//   node tools/gltf-validator/validate.mjs FILE.glb [FILE2.gltf ...]
//
// Prints, per file, the counts of errors, warnings, infos and hints and every message
// (severity, code, JSON pointer, text). Exit status: 0 when no file has an error, 1 when one
// has, 2 on bad usage or when a file cannot be read or is neither glTF nor GLB.
// Run `npm ci --prefix tools/gltf-validator` once to install the validator.

import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const kSeverity = ['error', 'warning', 'info', 'hint'];

// A .gltf may name external buffers or images beside it; a .glb holds its own.
function externalLoader(file) {
  return (uri) => readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)));
}

async function validateFile(file) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,  // report every issue, not the first 100
    writeTimestamp: false,
    externalResourceFunction: externalLoader(file),
  });
  const issues = report.issues;
  console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
              `${issues.numInfos} infos, ${issues.numHints} hints ` +
              `(validator ${report.validatorVersion})`);
  for (const m of issues.messages) {
    const where = m.pointer ?? (m.offset !== undefined ? `byte ${m.offset}` : '');
    console.log(`  ${kSeverity[m.severity] ?? m.severity} ${m.code} ${where}: ${m.message}`);
  }
  return issues.numErrors;
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node tools/gltf-validator/validate.mjs FILE.glb [FILE ...]');
  process.exit(2);
}
let errors = 0;
for (const file of files) {
  try {
    errors += await validateFile(file);
  } catch (e) {
    console.error(`${file}: cannot validate: ${e?.message ?? e}`);
    process.exit(2);
  }
}
process.exit(errors > 0 ? 1 : 0);
