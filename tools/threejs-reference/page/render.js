// Runs inside headless Chromium (served by ../images.mjs from localhost). Renders one case
// with three.js r187 and returns the picture as a PNG data URL plus the camera it used.
// See ../README.md, "Reference images".

import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { HDRLoader } from 'three/addons/loaders/HDRLoader.js';

const hdrCache = new Map();

async function environment(renderer, url) {
	if (!hdrCache.has(url)) {
		const hdr = await new HDRLoader().loadAsync(url);
		hdr.mapping = THREE.EquirectangularReflectionMapping;
		const pmrem = new THREE.PMREMGenerator(renderer);
		const target = pmrem.fromEquirectangular(hdr);
		pmrem.dispose();
		hdr.dispose();
		hdrCache.set(url, target.texture);
	}
	return hdrCache.get(url);
}

// `basic`: every material becomes a MeshBasicMaterial with the file's base colour factor,
// base colour map (its texture transform lives on the texture: offset/repeat/rotation from
// KHR_texture_transform), vertex colours, alpha mode (transparent / alphaTest), double-sidedness.
function toBasic(material) {
	const basic = new THREE.MeshBasicMaterial({
		name: material.name,
		color: material.color ? material.color.clone() : new THREE.Color(1, 1, 1),
		map: material.map ?? null,
		vertexColors: material.vertexColors,
		transparent: material.transparent,
		opacity: material.opacity,
		alphaTest: material.alphaTest,
		side: material.side,
		depthWrite: material.depthWrite,
	});
	return basic;
}

// The camera: explicit when the case gives one; otherwise framed on the posed bounds by the
// rule documented in README.md: look at the box centre from `direction`, at the smallest
// distance that keeps all 8 box corners inside the frustum with a 10% margin
// (tan(fov/2) / 1.1), then round to 4 decimals so the manifest and puppetry's --eye/--look-at
// are the same numbers.
function cameraFor(spec, box) {
	if (spec.eye) return spec;
	const round = (v) => Math.round(v * 1e4) / 1e4;
	const centre = box.getCenter(new THREE.Vector3());
	const up = new THREE.Vector3(...(spec.up ?? [0, 1, 0]));
	const back = new THREE.Vector3(...spec.direction).normalize(); // centre → eye
	const right = new THREE.Vector3().crossVectors(up, back).normalize();
	const trueUp = new THREE.Vector3().crossVectors(back, right);
	const t = Math.tan(THREE.MathUtils.degToRad(spec.fov) / 2) / 1.1;
	let distance = 0;
	for (let i = 0; i < 8; i++) {
		const corner = new THREE.Vector3(
			i & 1 ? box.max.x : box.min.x,
			i & 2 ? box.max.y : box.min.y,
			i & 4 ? box.max.z : box.min.z,
		).sub(centre);
		const z = corner.dot(back);
		distance = Math.max(distance, z + Math.abs(corner.dot(right)) / t, z + Math.abs(corner.dot(trueUp)) / t);
	}
	const eye = centre.clone().addScaledVector(back, distance);
	return {
		eye: eye.toArray().map(round),
		look_at: centre.toArray().map(round),
		up: up.toArray(),
		fov: spec.fov,
	};
}

// Near/far: puppetry picks them per frame from the visible bounds; three.js needs fixed ones.
// They only decide clipping and depth precision, so any pair bracketing the model with a
// sane ratio gives the same picture.
function nearFar(camera, box) {
	const eye = new THREE.Vector3(...camera.eye);
	const sphere = box.getBoundingSphere(new THREE.Sphere());
	const d = eye.distanceTo(sphere.center);
	const far = (d + sphere.radius) * 1.05;
	const near = Math.max((d - sphere.radius) * 0.95, far * 1e-4);
	return [near, far];
}

// One renderer (one WebGL context) for every case: the PMREM texture cached above belongs to
// the context that made it.
let renderer = null;
function rendererFor(width, height) {
	if (!renderer) {
		const canvas = document.createElement('canvas');
		document.body.appendChild(canvas);
		renderer = new THREE.WebGLRenderer({
			canvas,
			antialias: false,
			alpha: true,
			preserveDrawingBuffer: true,
		});
		renderer.setPixelRatio(1);
		renderer.setClearColor(0x000000, 0); // transparent background
		renderer.outputColorSpace = THREE.SRGBColorSpace;
	}
	renderer.setSize(width, height, false);
	return renderer;
}

window.renderCase = async function renderCase(c) {
	const renderer = rendererFor(c.width, c.height);
	const canvas = renderer.domElement;
	const gltf = await new GLTFLoader().loadAsync(c.model_url);
	const scene = new THREE.Scene();
	scene.add(gltf.scene);

	if (c.clip !== null) {
		const mixer = new THREE.AnimationMixer(gltf.scene);
		const action = mixer.clipAction(gltf.animations[c.clip.index]);
		action.setLoop(THREE.LoopOnce, 1);
		action.clampWhenFinished = true;
		action.play();
		mixer.setTime(c.time);
	}
	scene.updateMatrixWorld(true);

	if (c.variant === 'basic') {
		renderer.toneMapping = THREE.NoToneMapping;
		gltf.scene.traverse((o) => {
			if (o.isMesh) {
				o.material = Array.isArray(o.material) ? o.material.map(toBasic) : toBasic(o.material);
			}
		});
	} else if (c.variant === 'standard') {
		renderer.toneMapping = THREE.ACESFilmicToneMapping;
		renderer.toneMappingExposure = c.exposure;
		scene.environment = await environment(renderer, c.environment_url);
		scene.environmentIntensity = 1;
	} else {
		throw new Error(`unknown variant ${c.variant}`);
	}

	const box = new THREE.Box3().setFromObject(gltf.scene, true);
	const cam = cameraFor(c.camera, box);
	const [near, far] = nearFar(cam, box);
	const camera = new THREE.PerspectiveCamera(cam.fov, c.width / c.height, near, far);
	camera.position.set(...cam.eye);
	camera.up.set(...cam.up);
	camera.lookAt(new THREE.Vector3(...cam.look_at));
	camera.updateMatrixWorld(true);

	renderer.render(scene, camera);
	const png = canvas.toDataURL('image/png');
	const info = {
		camera: cam,
		near,
		far,
		bounds: { min: box.min.toArray(), max: box.max.toArray() },
		renderer: renderer.getContext().getParameter(renderer.getContext().VERSION),
	};
	renderer.renderLists.dispose();
	return { png, info };
};

window.threeRevision = THREE.REVISION;
window.pageReady = true;
