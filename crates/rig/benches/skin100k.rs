//! The `skin100k` workload of `../shared/BENCHMARKS.md`: 100 000 vertices, 64 random
//! rigid joint matrices, k = 1, 2, 4 influences with random weights summing to 1;
//! outputs P, PN and PNT. Reported in vertices per second, one row per kernel family the
//! CPU has (`skin100k/k4/PN/avx2`, `.../PN/scalar`; see `KernelFamily`).
//!
//! `skin100k/k4/P-cold` is the same job with every input and output flushed from the
//! caches before each call (`clflush`), so that it reads and writes DRAM: the worst case,
//! and what a VM whose neighbours have taken the shared L3 sees. It and `stream` run the
//! family `KernelFamily::active()` picks (`PUPPETRY_SIMD` to choose).
//!
//! `skin100k/kK/P-dq/FAMILY`, `.../PN-dq/FAMILY` and `.../PNT-dq/FAMILY` are
//! dual-quaternion skinning of the same mesh (`skin_dual_quaternion_fixed`, one row per
//! family as above), with the joints split into dual quaternions once before timing
//! (`joint_dual_quaternions`: 64 joints, a per-frame cost, not per vertex).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Mat4, Quat, Vec3, Vec4};
use puppetry_rig::skinning::{
    JointDq, KernelFamily, joint_dual_quaternions, skin_dual_quaternion_fixed, skin_fixed,
    skin_positions_fixed,
};
use std::hint::black_box;
#[cfg(target_arch = "x86_64")]
use std::time::{Duration, Instant};

const VERTICES: usize = 100_000;
const JOINTS: usize = 64;

/// Seeded generator (deterministic inputs).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / ((1u64 << 24) as f32)
    }
}

struct Mesh<const K: usize> {
    matrices: Vec<Mat4>,
    joints: Vec<[u16; K]>,
    weights: Vec<[f32; K]>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    tangents: Vec<Vec4>,
}

fn mesh<const K: usize>() -> Mesh<K> {
    let mut r = Rng(2024);
    let matrices = (0..JOINTS)
        .map(|_| {
            let axis = Vec3::new(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5).normalize();
            Mat4::from_rotation_translation(
                Quat::from_axis_angle(axis, r.next() * std::f32::consts::TAU),
                Vec3::new(r.next(), r.next(), r.next()) * 2.0 - 1.0,
            )
        })
        .collect();
    let joints = (0..VERTICES)
        .map(|_| [0u16; K].map(|_| (r.next() * (JOINTS as f32 - 0.01)) as u16))
        .collect();
    let weights = (0..VERTICES)
        .map(|_| {
            let w = [0.0f32; K].map(|_| 0.05 + r.next());
            let sum: f32 = w.iter().sum();
            w.map(|x| x / sum)
        })
        .collect();
    let positions = (0..VERTICES)
        .map(|_| Vec3::new(r.next(), r.next(), r.next()))
        .collect();
    let normals: Vec<Vec3> = (0..VERTICES)
        .map(|_| Vec3::new(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5).normalize())
        .collect();
    let tangents = normals
        .iter()
        .map(|n| n.any_orthonormal_vector().extend(1.0))
        .collect();
    Mesh {
        matrices,
        joints,
        weights,
        positions,
        normals,
        tangents,
    }
}

fn bench_k<const K: usize>(c: &mut Criterion) {
    let m = mesh::<K>();
    let mut group = c.benchmark_group(format!("skin100k/k{K}"));
    group.throughput(Throughput::Elements(VERTICES as u64));
    let mut p = vec![Vec3::ZERO; VERTICES];
    let mut n = vec![Vec3::ZERO; VERTICES];
    let mut t = vec![Vec4::ZERO; VERTICES];
    for family in families() {
        // Each row runs inside `force_on_this_thread`, so it measures that family
        // whatever PUPPETRY_SIMD says.
        let forced = |f: &mut dyn FnMut()| {
            family
                .force_on_this_thread(f)
                .expect("families() lists supported families only");
        };
        group.bench_function(format!("P/{family}"), |b| {
            b.iter(|| {
                forced(&mut || {
                    skin_positions_fixed::<K>(
                        &m.matrices,
                        &m.joints,
                        &m.weights,
                        &m.positions,
                        &mut p,
                    );
                });
                black_box(&p);
            });
        });
        group.bench_function(format!("PN/{family}"), |b| {
            b.iter(|| {
                forced(&mut || {
                    skin_fixed::<K>(
                        &m.matrices,
                        &m.joints,
                        &m.weights,
                        &m.positions,
                        Some(&m.normals),
                        None,
                        &mut p,
                        Some(&mut n),
                        None,
                    );
                });
                black_box((&p, &n));
            });
        });
        group.bench_function(format!("PNT/{family}"), |b| {
            b.iter(|| {
                forced(&mut || {
                    skin_fixed::<K>(
                        &m.matrices,
                        &m.joints,
                        &m.weights,
                        &m.positions,
                        Some(&m.normals),
                        Some(&m.tangents),
                        &mut p,
                        Some(&mut n),
                        Some(&mut t),
                    );
                });
                black_box((&p, &n, &t));
            });
        });
    }
    let mut dqs = vec![JointDq::IDENTITY; JOINTS];
    joint_dual_quaternions(&m.matrices, &mut dqs);
    for family in families() {
        let forced = |f: &mut dyn FnMut()| {
            family
                .force_on_this_thread(f)
                .expect("families() lists supported families only");
        };
        let dq = |p: &mut [Vec3], n: Option<&mut [Vec3]>, t: Option<&mut [Vec4]>| {
            let normals = n.is_some().then_some(&m.normals[..]);
            let tangents = t.is_some().then_some(&m.tangents[..]);
            skin_dual_quaternion_fixed::<K>(
                &dqs,
                &m.joints,
                &m.weights,
                &m.positions,
                normals,
                tangents,
                p,
                n,
                t,
            );
        };
        group.bench_function(format!("P-dq/{family}"), |b| {
            b.iter(|| {
                forced(&mut || dq(&mut p, None, None));
                black_box(&p);
            });
        });
        group.bench_function(format!("PN-dq/{family}"), |b| {
            b.iter(|| {
                forced(&mut || dq(&mut p, Some(&mut n), None));
                black_box((&p, &n));
            });
        });
        group.bench_function(format!("PNT-dq/{family}"), |b| {
            b.iter(|| {
                forced(&mut || dq(&mut p, Some(&mut n), Some(&mut t)));
                black_box((&p, &n, &t));
            });
        });
    }
    group.finish();
}

/// The kernel families this CPU has, highest first; the ones it lacks are named on
/// stderr once, so that a missing row is never a silent one.
fn families() -> Vec<KernelFamily> {
    static NOTED: std::sync::Once = std::sync::Once::new();
    NOTED.call_once(|| {
        for f in KernelFamily::ALL.iter().filter(|f| !f.is_supported()) {
            eprintln!("skin100k: no {f} rows: this CPU lacks {}", f.features());
        }
    });
    KernelFamily::supported().rev().collect()
}

/// Writes back and evicts every cache line of `bytes` from every cache level.
#[cfg(target_arch = "x86_64")]
fn flush(bytes: &[u8]) {
    use std::arch::x86_64::{_mm_clflush, _mm_mfence};
    for line in bytes.chunks(64) {
        // SAFETY: `line` is readable memory; clflush only evicts it.
        unsafe { _mm_clflush(line.as_ptr()) };
    }
    // SAFETY: a fence.
    unsafe { _mm_mfence() };
}

/// The raw bytes of a slice of plain numbers.
fn bytes<T: Copy>(v: &[T]) -> &[u8] {
    // SAFETY: glam vectors and arrays of u16/f32 have no padding or invalid bit patterns.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast(), std::mem::size_of_val(v)) }
}

#[cfg(target_arch = "x86_64")]
fn bench_cold(c: &mut Criterion) {
    let m = mesh::<4>();
    let mut group = c.benchmark_group("skin100k/k4");
    group.throughput(Throughput::Elements(VERTICES as u64));
    let mut p = vec![Vec3::ZERO; VERTICES];
    group.bench_function("P-cold", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                flush(bytes(&m.joints));
                flush(bytes(&m.weights));
                flush(bytes(&m.positions));
                flush(bytes(&p));
                let start = Instant::now();
                skin_positions_fixed::<4>(&m.matrices, &m.joints, &m.weights, &m.positions, &mut p);
                total += start.elapsed();
                black_box(&p);
            }
            total
        });
    });
    group.bench_function("stream", |b| {
        b.iter(|| {
            black_box(stream(&m.joints, &m.weights, &m.positions, &mut p));
        });
    });
    group.finish();
}

/// Reads every byte of the positions job's inputs and writes every byte of its output,
/// with no arithmetic between (the bytes OR-ed together, the positions copied).
fn stream(joints: &[[u16; 4]], weights: &[[f32; 4]], positions: &[Vec3], out: &mut [Vec3]) -> u64 {
    let mut acc = 0u64;
    for bytes in [bytes(joints), bytes(weights)] {
        let (words, rest) = bytes.as_chunks::<8>();
        acc |= words.iter().fold(0u64, |a, w| a | u64::from_ne_bytes(*w));
        acc |= rest.iter().fold(0u64, |a, &b| a | u64::from(b));
    }
    out.copy_from_slice(positions);
    acc
}

fn bench(c: &mut Criterion) {
    bench_k::<1>(c);
    bench_k::<2>(c);
    bench_k::<4>(c);
    #[cfg(target_arch = "x86_64")]
    bench_cold(c);
}

criterion_group!(benches, bench);
criterion_main!(benches);
