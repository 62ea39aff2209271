// Renders three.js r187 reference IMAGES in headless Chromium for tests/threejs_images.rs.
// See README.md in this folder, "Reference images".
//
//   npm ci
//   node images.mjs                   # rewrites ../../tests/reference/threejs/images/*
//   node images.mjs --only Fox        # only the cases whose name contains "Fox"
//
// Serves this folder's page/, three from node_modules, ../shared/models and
// ../shared/environments on 127.0.0.1 (a random port), drives /usr/bin/chromium (Debian's
// package; override with CHROMIUM=path) through puppeteer-core, calls the page's
// renderCase() per case and writes each PNG and one manifest.json with the exact camera,
// pose and settings of every case.

import { createServer } from 'node:http';
import { readFileSync, writeFileSync, mkdirSync, mkdtempSync, readdirSync, unlinkSync, rmSync, statSync } from 'node:fs';
import { dirname, join, resolve, sep, extname } from 'node:path';
import { tmpdir } from 'node:os';
import { fileURLToPath } from 'node:url';
import puppeteer from 'puppeteer-core';

const HERE = dirname(fileURLToPath(import.meta.url));
const WORKSPACE = resolve(HERE, '..', '..');
const SHARED = resolve(WORKSPACE, '..', 'shared');
const OUT_DIR = join(WORKSPACE, 'tests', 'reference', 'threejs', 'images');
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const SIZE = 256;
const FOV = 30; // vertical, degrees (three.js PerspectiveCamera.fov and puppetry --fov are both vertical)
const ENVIRONMENT = 'chinese_garden_1k.hdr';

// ---------------------------------------------------------------------------------------------
// The cases. `clip`: index into the glTF `animations` array, or null for the rest pose;
// `direction`: from the posed bounds' centre towards the eye (see page/render.js, cameraFor);
// every case is rendered in both variants.
const CASES = [
	{ name: 'CesiumMan', model: 'CesiumMan/CesiumMan.glb', clip: 0, time: 1.0, direction: [0.5, 0.25, 1] },
	{ name: 'Fox', model: 'Fox/Fox.glb', clip: 1, time: 0.4, direction: [1, 0.45, 0.8] },
	{ name: 'DamagedHelmet', model: 'DamagedHelmet/DamagedHelmet.glb', clip: null, direction: [0.35, 0.2, 1] },
	// extras: texture transform, vertex colours, many materials, morphs, negative scale
	{ name: 'TextureTransformTest', model: 'TextureTransformTest/TextureTransformTest.gltf', clip: null, direction: [0, 0, 1] },
	{ name: 'RecursiveSkeletons', model: 'RecursiveSkeletons/RecursiveSkeletons.glb', clip: 0, time: 1.0, direction: [0.6, 0.4, 1] },
	{ name: 'BrainStem', model: 'BrainStem/BrainStem.glb', clip: 0, time: 3.0, direction: [0.4, 0.2, 1] },
	{ name: 'RobotExpressive', model: 'RobotExpressive/RobotExpressive.glb', clip: 0, time: 0.5, direction: [0.5, 0.3, 1] },
	{ name: 'MorphStressTest', model: 'MorphStressTest/MorphStressTest.glb', clip: 1, time: 1.0, direction: [0.3, 0.5, 1] },
	{ name: 'greenman', model: 'greenman/greenman.glb', clip: 2, time: 0.5, direction: [0.5, 0.25, 1] },
	{ name: 'NegativeScaleTest', model: 'NegativeScaleTest/NegativeScaleTest.glb', clip: null, direction: [0.3, 0.3, 1] },
	// the project's own board of KHR_materials_* layers (assets/materials.glb, from gen-assets)
	{ name: 'MaterialLayers', model: 'materials.glb', root: 'assets', clip: null, direction: [0, 0, 1] },
];
const VARIANTS = ['basic', 'standard'];

// ---------------------------------------------------------------------------------------------
// A static file server over fixed roots; nothing outside them is reachable.
const ROOTS = {
	'/page/': join(HERE, 'page'),
	'/three/': join(HERE, 'node_modules', 'three'),
	'/models/': join(SHARED, 'models'),
	'/assets/': join(WORKSPACE, 'assets'),
	'/environments/': join(SHARED, 'environments'),
};
const TYPES = {
	'.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json',
	'.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream',
	'.png': 'image/png', '.jpg': 'image/jpeg', '.jpeg': 'image/jpeg', '.hdr': 'application/octet-stream',
};

function serve(req, res) {
	const url = new URL(req.url, 'http://localhost');
	const path = decodeURIComponent(url.pathname === '/' ? '/page/index.html' : url.pathname);
	for (const [prefix, root] of Object.entries(ROOTS)) {
		if (!path.startsWith(prefix)) continue;
		const file = resolve(root, '.' + path.slice(prefix.length - 1));
		if (file !== root && !file.startsWith(root + sep)) break;
		try {
			if (!statSync(file).isFile()) break;
			res.writeHead(200, { 'content-type': TYPES[extname(file).toLowerCase()] ?? 'application/octet-stream' });
			res.end(readFileSync(file));
			return;
		} catch {
			break;
		}
	}
	res.writeHead(404);
	res.end('not found');
}

// ---------------------------------------------------------------------------------------------
const args = process.argv.slice(2);
const only = args[0] === '--only' ? args[1] : null;
if (args.length && !only) {
	console.error('usage: node images.mjs [--only NAME]');
	process.exit(2);
}

const server = createServer(serve);
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const base = `http://127.0.0.1:${server.address().port}`;
const profile = mkdtempSync(join(tmpdir(), 'puppetry-chromium-'));
const browser = await puppeteer.launch({
	executablePath: CHROMIUM,
	headless: true,
	userDataDir: profile,
	args: [
		'--no-sandbox', '--headless', '--use-gl=angle', '--use-angle=swiftshader',
		'--enable-unsafe-swiftshader', '--disable-gpu-sandbox', '--disable-background-networking',
		'--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic',
	],
});

let failed = false;
try {
	const page = await browser.newPage();
	page.on('console', (m) => console.error(`[page] ${m.text()}`));
	page.on('response', (r) => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) { console.error(`[http ${r.status()}] ${r.url()}`); failed = true; } });
	page.on('pageerror', (e) => { console.error(`[page error] ${e.message}`); failed = true; });
	await page.setViewport({ width: SIZE, height: SIZE, deviceScaleFactor: 1 });
	await page.goto(`${base}/page/index.html`);
	await page.waitForFunction('window.pageReady === true', { timeout: 30_000 });
	const revision = await page.evaluate('window.threeRevision');
	const chromium = await browser.version();

	mkdirSync(OUT_DIR, { recursive: true });
	const manifestPath = join(OUT_DIR, 'manifest.json');
	let previous = [];
	if (only) {
		try { previous = JSON.parse(readFileSync(manifestPath, 'utf8')).cases; } catch { previous = []; }
	} else {
		for (const f of readdirSync(OUT_DIR)) if (f.endsWith('.png')) unlinkSync(join(OUT_DIR, f));
	}
	const entries = [];
	let webgl = null;
	for (const c of CASES) {
		for (const variant of VARIANTS) {
			const name = `${c.name}__${variant}`;
			if (only && !name.includes(only)) {
				const old = previous.find((p) => p.name === name);
				if (old) entries.push(old);
				continue;
			}
			const job = {
				variant,
				width: SIZE,
				height: SIZE,
				model_url: `${base}/${c.root ?? 'models'}/${c.model}`,
				environment_url: `${base}/environments/${ENVIRONMENT}`,
				clip: c.clip === null ? null : { index: c.clip },
				time: c.time ?? null,
				exposure: 1,
				camera: { direction: c.direction, fov: FOV },
			};
			const { png, info } = await page.evaluate((j) => window.renderCase(j), job);
			webgl ??= info.renderer;
			const bytes = Buffer.from(png.replace(/^data:image\/png;base64,/, ''), 'base64');
			writeFileSync(join(OUT_DIR, `${name}.png`), bytes);
			entries.push({
				name,
				image: `${name}.png`,
				model: c.model,
				// where `model` lies: ../shared/models, or the workspace's assets/
				model_root: c.root ?? 'models',
				clip: c.clip === null ? null : { index: c.clip },
				time: c.time ?? null,
				variant,
				width: SIZE,
				height: SIZE,
				camera: info.camera,
				three_near_far: [info.near, info.far],
				background: 'transparent',
				antialias: false,
				output_color_space: 'srgb',
				tone_mapping: variant === 'basic' ? 'none' : 'aces',
				exposure: variant === 'basic' ? null : 1,
				environment: variant === 'basic' ? null : `environments/${ENVIRONMENT}`,
				lights: 'none',
				bounds: info.bounds,
			});
			console.log(`${name}: eye ${info.camera.eye} look_at ${info.camera.look_at} (${bytes.length} B)`);
		}
	}
	const manifest = {
		generator: `three.js r${revision} (three@0.${revision}.0) in Chromium ${chromium}, tools/threejs-reference/images.mjs`,
		three: `0.${revision}.0`,
		chromium,
		webgl: `${webgl} (ANGLE on SwiftShader)`,
		cases: entries,
	};
	writeFileSync(manifestPath, JSON.stringify(manifest, null, '\t') + '\n');
} finally {
	await browser.close();
	server.close();
	rmSync(profile, { recursive: true, force: true });
}
if (failed) process.exit(1);
