// Generates three.js reference poses for puppetry's `pose --json` integration test
// (tests/threejs_reference.rs). See README.md in this folder.
//
//   npm ci
//   node reference.mjs                 # writes ../../tests/reference/threejs/*.json
//   node reference.mjs --only Fox      # only the cases whose model folder contains "Fox"
//   node reference.mjs --print MODEL [CLIP TIME]   # print one pose to stdout, write nothing
//
// Each output file has puppetry's `pose --json` shape plus a few fields the test needs:
//   { "generator", "model" (path relative to ../shared/models), "clip": {index, name} | null,
//     "time": seconds | null, "bbox_diagonal" (of the posed world-space positions),
//     "nodes": [{node, name, world: [16, column-major]}],
//     "primitives": [{node, mesh, primitive, count, indices?, positions: [[x, y, z], ...]}] }
// `count` is the primitive's full vertex count; when `indices` is present only those vertices
// (in that order) are in `positions`, otherwise all `count` of them are.

import { readFileSync, writeFileSync, mkdirSync, readdirSync, unlinkSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const HERE = dirname(fileURLToPath(import.meta.url));
const WORKSPACE = resolve(HERE, '..', '..');
const MODELS = resolve(WORKSPACE, '..', 'shared', 'models');
const OUT_DIR = join(WORKSPACE, 'tests', 'reference', 'threejs');
const MAX_FILE_BYTES = 300_000;
const AFTER_END = 10.0; // seconds; later than the end of every clip used with it

// ---------------------------------------------------------------------------------------------
// The cases. `clip` is an index into gltf.animations (= the glTF `animations` array) or a clip
// name; `times` are seconds; `clip: null` is the rest pose (no animation applied).
const CASES = [
	{ model: 'SimpleSkin/SimpleSkin.gltf', clip: 0, times: [1.0, 2.75] },
	{ model: 'RiggedSimple/RiggedSimple.glb', clip: 0, times: [0.5] },
	{ model: 'RiggedFigure/RiggedFigure.glb', clip: 0, times: [0.6] },
	{ model: 'CesiumMan/CesiumMan.glb', clip: 0, times: [1.0] },
	{ model: 'Fox/Fox.glb', clip: 'Survey', times: [1.3] },
	{ model: 'Fox/Fox.glb', clip: 'Walk', times: [0.4] },
	{ model: 'Fox/Fox.glb', clip: 'Run', times: [0.7] },
	{ model: 'BrainStem/BrainStem.glb', clip: 0, times: [3.0] },
	{ model: 'RecursiveSkeletons/RecursiveSkeletons.glb', clip: 0, times: [1.0] },
	{ model: 'RobotExpressive/RobotExpressive.glb', clip: 'Dance', times: [0.5] },
	// Every clip drives the Head mesh's 3 face morph weights (Angry, Surprised, Sad); all keys
	// are 0 in this file, so this checks the weights channel plumbing, not morph arithmetic.
	{ model: 'RobotExpressive/RobotExpressive.glb', clip: 'Yes', times: [0.6] },
	...Array.from({ length: 9 }, (_, i) => ({
		model: 'InterpolationTest/InterpolationTest.glb', clip: i, times: [0.5, 1.25, AFTER_END],
	})),
	{ model: 'AnimatedMorphCube/AnimatedMorphCube.glb', clip: 0, times: [1.0] },
	{ model: 'SimpleMorph/SimpleMorph.gltf', clip: 0, times: [1.5] },
	{ model: 'greenman/greenman.glb', clip: '2_move', times: [0.5] },
	{ model: 'Wizard/Wizard.glb', clip: 'Spell1', times: [0.6] },
	{ model: 'raylib_robot/robot.glb', clip: 'Robot_Wave', times: [0.9] },
	{ model: 'NegativeScaleTest/NegativeScaleTest.glb', clip: null },
	{ model: 'OrientationTest/OrientationTest.glb', clip: null },
	{ model: 'SimpleSparseAccessor/SimpleSparseAccessor.gltf', clip: null },
	{ model: 'AnimatedMorphCubeQuantized/AnimatedMorphCube.gltf', clip: null },
	// extras beyond the issue's list
	{ model: 'AnimatedMorphCubeQuantized/AnimatedMorphCube.gltf', clip: 0, times: [1.0] },
	{ model: 'MorphStressTest/MorphStressTest.glb', clip: 'TheWave', times: [1.0] },
	{ model: 'BoxAnimated/BoxAnimated.glb', clip: 0, times: [1.5] },
	{ model: 'AnimatedTriangle/AnimatedTriangle.gltf', clip: 0, times: [0.3] },
	{ model: 'RiggedSimple/RiggedSimple.glb', clip: null },
];

// ---------------------------------------------------------------------------------------------
// Loading. three's GLTFLoader needs a DOM for images (ImageBitmapLoader / ImageLoader), and
// FileLoader uses fetch(), which in Node cannot read plain file paths. So we read the file here,
// strip everything image-related from a copy of the JSON (materials become empty materials with
// the same indices; images, textures and samplers go), turn every buffer (the GLB BIN chunk and
// external .bin files) into a data: URI, and hand the JSON text to GLTFLoader.parse. Geometry,
// skins and animations are untouched.

// FileLoader reports progress with the DOM's ProgressEvent, which Node 20 lacks.
if (typeof globalThis.ProgressEvent === 'undefined') {
	globalThis.ProgressEvent = class ProgressEvent extends Event {
		constructor(type, init = {}) {
			super(type);
			this.lengthComputable = init.lengthComputable ?? false;
			this.loaded = init.loaded ?? 0;
			this.total = init.total ?? 0;
		}
	};
}

const TEXTURE_EXTENSIONS = /^(KHR_texture_|KHR_materials_|EXT_texture_|KHR_lights_punctual$)/;

function readGltfJson(file) {
	const bytes = readFileSync(file);
	if (bytes.length >= 12 && bytes.readUInt32LE(0) === 0x46546c67) {
		// GLB: header (magic, version, length), then chunks (length, type, data)
		let offset = 12;
		let json = null;
		let bin = null;
		while (offset + 8 <= bytes.length) {
			const len = bytes.readUInt32LE(offset);
			const type = bytes.readUInt32LE(offset + 4);
			const data = bytes.subarray(offset + 8, offset + 8 + len);
			if (type === 0x4e4f534a) json = JSON.parse(new TextDecoder().decode(data));
			else if (type === 0x004e4942) bin = data;
			offset += 8 + len;
		}
		if (json === null) throw new Error(`${file}: GLB without a JSON chunk`);
		if (json.buffers && json.buffers[0] && json.buffers[0].uri === undefined) {
			if (bin === null) throw new Error(`${file}: buffer 0 has no uri and the GLB no BIN chunk`);
			json.buffers[0].uri = 'data:application/octet-stream;base64,' + bin.toString('base64');
		}
		return json;
	}
	return JSON.parse(bytes.toString('utf8'));
}

function prepareJson(file) {
	const json = readGltfJson(file);
	for (const buffer of json.buffers || []) {
		if (buffer.uri !== undefined && !buffer.uri.startsWith('data:')) {
			const data = readFileSync(join(dirname(file), decodeURIComponent(buffer.uri)));
			buffer.uri = 'data:application/octet-stream;base64,' + data.toString('base64');
		}
	}
	delete json.images;
	delete json.textures;
	delete json.samplers;
	if (json.materials) json.materials = json.materials.map((m) => (m.name ? { name: m.name } : {}));
	if (json.extensionsUsed) json.extensionsUsed = json.extensionsUsed.filter((e) => !TEXTURE_EXTENSIONS.test(e));
	if (json.extensionsRequired) json.extensionsRequired = json.extensionsRequired.filter((e) => !TEXTURE_EXTENSIONS.test(e));
	return json;
}

function loadGltf(file) {
	const json = prepareJson(file);
	const loader = new GLTFLoader();
	return new Promise((resolveLoad, reject) => {
		loader.parse(JSON.stringify(json), '', resolveLoad, reject);
	});
}

// ---------------------------------------------------------------------------------------------
// Posing

function sceneNodeIndices(json) {
	// every node reachable from the default scene (three loads `json.scene || 0`)
	const scene = json.scenes[json.scene || 0];
	const out = [];
	const stack = [...(scene.nodes || [])].reverse();
	while (stack.length) {
		const n = stack.pop();
		out.push(n);
		for (const c of [...(json.nodes[n].children || [])].reverse()) stack.push(c);
	}
	return out.sort((a, b) => a - b);
}

function resolveClip(gltf, clip) {
	if (clip === null) return null;
	const json = gltf.parser.json;
	let index = clip;
	if (typeof clip === 'string') {
		index = (json.animations || []).findIndex((a) => a.name === clip);
		if (index < 0) throw new Error(`no clip named ${clip}`);
	}
	if (!gltf.animations[index]) throw new Error(`no clip ${index}`);
	return index;
}

// glTF requires unit quaternions, but a few sample files store rounded ones (SimpleSkin's keys
// are (0, 0, 0.707, 0.707), |q| = 0.99985). three uses them as given, and Object3D's matrix
// compose then yields a slightly non-rigid matrix (a 3e-4 error in SimpleSkin's joint matrix);
// we normalise LINEAR/STEP rotation keys first, as a spec-following importer does. CUBICSPLINE
// tracks are left alone: three normalises their output itself.
function normalizeRotationKeys(clip) {
	for (const track of clip.tracks) {
		if (!(track instanceof THREE.QuaternionKeyframeTrack)) continue;
		if (track.createInterpolant.isInterpolantFactoryMethodGLTFCubicSpline) continue;
		const v = track.values;
		for (let i = 0; i + 3 < v.length; i += 4) {
			const len = Math.hypot(v[i], v[i + 1], v[i + 2], v[i + 3]);
			if (len > 0) for (let k = 0; k < 4; k++) v[i + k] /= len;
		}
	}
}

async function pose(modelRel, clip, time) {
	const gltf = await loadGltf(join(MODELS, modelRel));
	const json = gltf.parser.json;
	const scene = gltf.scene;
	const clipIndex = resolveClip(gltf, clip);

	if (clipIndex !== null) {
		normalizeRotationKeys(gltf.animations[clipIndex]);
		const mixer = new THREE.AnimationMixer(scene);
		const action = mixer.clipAction(gltf.animations[clipIndex]);
		// Hold the last key after the end (LoopOnce clamps, clampWhenFinished keeps the action
		// applied); before the first key three holds the first value.
		action.setLoop(THREE.LoopOnce, 1);
		action.clampWhenFinished = true;
		action.play();
		mixer.setTime(time);
	}
	scene.updateMatrixWorld(true);

	// three object for each glTF node, via parser.associations
	const objectOfNode = new Map();
	scene.traverse((o) => {
		const a = gltf.parser.associations.get(o);
		if (a && a.nodes !== undefined) {
			if (objectOfNode.has(a.nodes)) throw new Error(`node ${a.nodes} appears twice`);
			objectOfNode.set(a.nodes, o);
		}
	});

	const nodeIndices = sceneNodeIndices(json);
	const nodes = nodeIndices.map((n) => {
		const o = objectOfNode.get(n);
		if (!o) throw new Error(`node ${n} not found in three's scene`);
		return { node: n, name: json.nodes[n].name ?? null, world: Array.from(o.matrixWorld.elements) };
	});

	// primitives: every mesh object, mapped to (node, mesh, primitive)
	const primitives = [];
	scene.traverse((o) => {
		if (!o.isMesh && !o.isPoints && !o.isLine) return;
		const a = gltf.parser.associations.get(o);
		if (!a || a.meshes === undefined || a.primitives === undefined) throw new Error(`mesh object ${o.name} without association`);
		let p = o;
		while (p && (gltf.parser.associations.get(p)?.nodes === undefined)) p = p.parent;
		if (!p) throw new Error(`mesh object ${o.name} has no glTF node`);
		const node = gltf.parser.associations.get(p).nodes;
		if (json.nodes[node].mesh !== a.meshes) throw new Error(`node ${node} has mesh ${json.nodes[node].mesh}, three says ${a.meshes}`);
		const attr = o.geometry.attributes.position;
		const positions = [];
		const v = new THREE.Vector3();
		for (let i = 0; i < attr.count; i++) {
			if (o.isMesh) o.getVertexPosition(i, v); // morph targets, then skinning (SkinnedMesh)
			else v.fromBufferAttribute(attr, i);
			v.applyMatrix4(o.matrixWorld);
			positions.push([v.x, v.y, v.z]);
		}
		primitives.push({ node, mesh: a.meshes, primitive: a.primitives, count: attr.count, positions });
	});
	primitives.sort((x, y) => x.node - y.node || x.primitive - y.primitive);

	const min = [Infinity, Infinity, Infinity];
	const max = [-Infinity, -Infinity, -Infinity];
	for (const prim of primitives) {
		for (const q of prim.positions) {
			for (let k = 0; k < 3; k++) {
				if (!Number.isFinite(q[k])) throw new Error(`non-finite position in node ${prim.node}`);
				min[k] = Math.min(min[k], q[k]);
				max[k] = Math.max(max[k], q[k]);
			}
		}
	}
	const diagonal = primitives.length ? Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]) : 0;

	return {
		generator: `three.js r${THREE.REVISION} GLTFLoader + AnimationMixer, tools/threejs-reference/reference.mjs`,
		model: modelRel,
		clip: clipIndex === null ? null : { index: clipIndex, name: json.animations[clipIndex].name ?? null },
		duration: clipIndex === null ? null : gltf.animations[clipIndex].duration,
		time: clipIndex === null ? null : time,
		bbox_diagonal: diagonal,
		nodes,
		primitives,
	};
}

// ---------------------------------------------------------------------------------------------
// Output: one node / primitive per line, numbers to 9 significant digits.

function num(x) {
	if (!Number.isFinite(x)) throw new Error(`non-finite number ${x}`);
	if (Math.abs(x) < 1e-12) return '0';
	return String(Number(x.toPrecision(9)));
}

function render(p, step) {
	const lines = [];
	lines.push('{');
	lines.push(`  "generator": ${JSON.stringify(p.generator)},`);
	lines.push(`  "model": ${JSON.stringify(p.model)},`);
	lines.push(`  "clip": ${JSON.stringify(p.clip)},`);
	lines.push(`  "duration": ${p.duration === null ? 'null' : num(p.duration)},`);
	lines.push(`  "time": ${p.time === null ? 'null' : num(p.time)},`);
	lines.push(`  "bbox_diagonal": ${num(p.bbox_diagonal)},`);
	lines.push('  "nodes": [');
	p.nodes.forEach((n, i) => {
		const comma = i + 1 < p.nodes.length ? ',' : '';
		lines.push(`    {"node": ${n.node}, "name": ${JSON.stringify(n.name)}, "world": [${n.world.map(num).join(', ')}]}${comma}`);
	});
	lines.push('  ],');
	lines.push('  "primitives": [');
	p.primitives.forEach((prim, i) => {
		const comma = i + 1 < p.primitives.length ? ',' : '';
		let idx = null;
		if (step > 1) {
			idx = [];
			for (let j = 0; j < prim.count; j += step) idx.push(j);
			if (idx[idx.length - 1] !== prim.count - 1) idx.push(prim.count - 1);
		}
		const kept = idx === null ? prim.positions : idx.map((j) => prim.positions[j]);
		const head = `{"node": ${prim.node}, "mesh": ${prim.mesh}, "primitive": ${prim.primitive}, "count": ${prim.count}, `;
		const indices = idx === null ? '' : `"indices": [${idx.join(', ')}], `;
		const pos = `"positions": [${kept.map((q) => `[${q.map(num).join(', ')}]`).join(', ')}]`;
		lines.push(`    ${head}${indices}${pos}}${comma}`);
	});
	lines.push('  ]');
	lines.push('}');
	return lines.join('\n') + '\n';
}

function renderWithinLimit(p) {
	let step = 1;
	for (;;) {
		const text = render(p, step);
		if (text.length <= MAX_FILE_BYTES) return { text, step };
		const total = p.primitives.reduce((s, q) => s + q.count, 0);
		const withoutPositions = render({ ...p, primitives: [] }, 1).length;
		const perVertex = (text.length - withoutPositions) / Math.ceil(total / step);
		const budget = Math.max(1, (MAX_FILE_BYTES * 0.95 - withoutPositions) / (perVertex * 1.15));
		step = Math.max(step + 1, Math.ceil(total / budget));
	}
}

function fileName(c, clipIndex, clipName, time) {
	const model = c.model.split('/')[0];
	if (clipIndex === null) return `${model}__rest.json`;
	const clip = clipName ? clipName.replace(/[^A-Za-z0-9_-]+/g, '_') : `clip${clipIndex}`;
	return `${model}__${clipIndex}_${clip}__t${time}.json`;
}

async function main() {
	const args = process.argv.slice(2);
	if (args[0] === '--print') {
		const clip = args[2] === undefined ? null : (/^\d+$/.test(args[2]) ? Number(args[2]) : args[2]);
		const p = await pose(args[1], clip, Number(args[3] ?? 0));
		process.stdout.write(render(p, 1));
		return;
	}
	const only = args[0] === '--only' ? args[1] : null;
	mkdirSync(OUT_DIR, { recursive: true });
	if (only === null) {
		for (const f of readdirSync(OUT_DIR)) if (f.endsWith('.json')) unlinkSync(join(OUT_DIR, f));
	}
	for (const c of CASES) {
		if (only !== null && !c.model.includes(only)) continue;
		for (const time of c.clip === null ? [null] : c.times) {
			const p = await pose(c.model, c.clip, time);
			const { text, step } = renderWithinLimit(p);
			const name = fileName(c, p.clip?.index ?? null, p.clip?.name ?? null, time);
			writeFileSync(join(OUT_DIR, name), text);
			const verts = p.primitives.reduce((s, q) => s + q.count, 0);
			console.log(`${name}: ${p.nodes.length} nodes, ${p.primitives.length} primitives, ${verts} vertices` +
				`${step > 1 ? ` (1 vertex in ${step} kept)` : ''}, ${text.length} bytes`);
		}
	}
}

main().catch((e) => {
	console.error(e);
	process.exit(1);
});
