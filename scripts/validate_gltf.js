#!/usr/bin/env node
// Runs the Khronos glTF-Validator (npm gltf-validator, pinned in scripts/package.json) on .gltf and .glb files,
// offline: external buffers are read from disk next to the .gltf.
//
// Usage: node scripts/validate_gltf.js FILE.gltf|FILE.glb [...]
// A file passes with 0 errors AND 0 warnings (infos and hints are printed, not failures). Exit status: 0 when
// every file passes, 1 when one has an error or a warning (each message printed with file, code and JSON
// pointer), 2 when the validator itself could not run.
'use strict';

const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

const SEVERITY = ['error', 'warning', 'info', 'hint'];

async function validate(file) {
  const full = path.resolve(file);
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(full)), {
    uri: path.basename(full),
    maxIssues: 0, // no limit
    writeTimestamp: false,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(path.dirname(full), decodeURIComponent(uri)), (err, data) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
  });
  const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
  const info = report.info || {};
  console.log(`${file}: validator ${report.validatorVersion}: ${numErrors} errors, ${numWarnings} warnings, ` +
    `${numInfos} infos, ${numHints} hints (${info.animationCount} animations, skins: ${info.hasSkins}, ` +
    `${info.totalVertexCount} vertices, resources: ${(info.resources || []).map((r) => `${r.pointer} ${r.storage}`).join('; ')})`);
  for (const m of messages) {
    const sev = SEVERITY[m.severity] || String(m.severity);
    const line = `  ${sev.toUpperCase()} ${m.code} at ${m.pointer || '(file)'}: ${m.message}`;
    if (m.severity <= 1) console.error(`${file}:${line}`); else console.log(line);
  }
  return numErrors === 0 && numWarnings === 0;
}

async function main() {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error('usage: node scripts/validate_gltf.js FILE.gltf|FILE.glb [...]');
    return 2;
  }
  let failed = 0;
  for (const f of files) {
    if (!(await validate(f))) {
      console.error(`FAIL ${f}: glTF-Validator reports errors or warnings (listed above)`);
      failed += 1;
    }
  }
  console.log(`validate_gltf: ${files.length - failed} of ${files.length} files clean`);
  return failed ? 1 : 0;
}

main().then((code) => process.exit(code), (err) => {
  console.error(`validate_gltf: the validator could not run: ${err && err.stack ? err.stack : err}`);
  process.exit(2);
});
