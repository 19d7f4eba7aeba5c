// Regenerates css_bezier_reference.json from the reference npm package `bezier-easing`.
//
//   cd /tmp && npm install bezier-easing && node /path/to/tests/spline/data/make_css_reference.mjs
//
// The package is resolved from the current directory, the JSON is written next to this script.
import { writeFileSync, readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

// Load the package's ES-module entry (its "import" export), as a browser bundle would.
// The CommonJS build shipped beside it in 3.2.0 is an older algorithm that
// extrapolates outside [0, 1] instead of clamping, so it is not used.
const pkgDir = join(process.cwd(), "node_modules", "bezier-easing");
const pkg = JSON.parse(readFileSync(join(pkgDir, "package.json"), "utf8"));
const entry = pkg.exports?.["."]?.import ?? pkg.module ?? pkg.main;
const bezier = (await import(pathToFileURL(join(pkgDir, entry)).href)).default;

// Small deterministic PRNG (mulberry32) so the random curves are the same on every run.
function mulberry32(seed) {
  return () => {
    seed = (seed + 0x6d2b79f5) | 0;
    let t = Math.imul(seed ^ (seed >>> 15), 1 | seed);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
const rand = mulberry32(20261213);

const curves = [
  { name: "ease", p: [0.25, 0.1, 0.25, 1] },
  { name: "ease-in", p: [0.42, 0, 1, 1] },
  { name: "ease-out", p: [0, 0, 0.58, 1] },
  { name: "ease-in-out", p: [0.42, 0, 0.58, 1] },
  { name: "linear", p: [0, 0, 1, 1] },
  { name: "easeInOutBack", p: [0.68, -0.6, 0.32, 1.6] },
  { name: "easeOutExpo", p: [0.16, 1, 0.3, 1] },
  { name: "easeInCirc", p: [0.55, 0, 1, 0.45] },
  { name: "flat-ends", p: [0, 0, 0, 1] },
  { name: "all-zero", p: [0, 0, 0, 0] },
  { name: "x-only-ends", p: [1, 0, 1, 1] },
  { name: "strong-overshoot", p: [0.5, -2, 0.5, 3] },
  { name: "nearly-quadratic", p: [1 / 3, 0.2, 2 / 3, 0.9] },
  // ill-conditioned near progress 0.5 (x'(0.5) = 0): kept for information, tests skip that zone
  { name: "ill-conditioned", p: [1, 0, 0, 1] },
];
for (let i = 0; i < 40; i++) {
  const y = () => -1.5 + 4 * rand();
  curves.push({ name: `random-${i}`, p: [rand(), y(), rand(), y()] });
}

const xs = [-0.5, 0, 1e-9, 1e-6, 1e-3];
for (let i = 1; i < 100; i++) xs.push(i / 100);
xs.push(0.123456789, 0.5 + 1e-6, 0.999, 1 - 1e-6, 1 - 1e-9, 1, 1.5);
for (let i = 0; i < 40; i++) xs.push(rand());

const out = {
  source: `bezier-easing ${pkg.version} (npm), node ${process.version}`,
  x: xs,
  curves: curves.map(({ name, p }) => {
    const f = bezier(...p);
    return { name, points: p, y: xs.map((x) => f(x)) };
  }),
};
const target = join(dirname(fileURLToPath(import.meta.url)), "css_bezier_reference.json");
// One curve per line: small diffs when the reference changes.
const lines = out.curves.map((c) => "  " + JSON.stringify(c));
const text = `{"source": ${JSON.stringify(out.source)},\n "x": ${JSON.stringify(out.x)},\n "curves": [\n${lines.join(",\n")}\n]}\n`;
writeFileSync(target, text);
console.log(`wrote ${curves.length} curves x ${xs.length} samples to ${target}`);
