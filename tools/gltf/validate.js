// Validates binary glTF files with the Khronos glTF-Validator; prints one JSON summary per file
// and exits 1 when any has an error or a warning.
const fs = require('fs');
const validator = require('gltf-validator');
(async () => {
  let failed = false;
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    const issues = report.issues;
    console.log(JSON.stringify({file, errors: issues.numErrors, warnings: issues.numWarnings,
      messages: issues.messages.slice(0, 10).map(m => `${m.code}: ${m.message} (${m.pointer || ''})`)}));
    failed = failed || issues.numErrors > 0 || issues.numWarnings > 0;
  }
  process.exit(failed ? 1 : 0);
})();
