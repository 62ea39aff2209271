//! The script API: every function [`register`] binds on the engine — clip layers, IK
//! chains, limits and look-ats, queries on the FK pose — each charged
//! [`API_CALL_OPERATIONS`] and allowed only inside script functions.

use super::args::{iteration_count, quat_arg, string_arg, tolerance_metres, unit_weight};
use super::limit::parse_limit;
use super::{API_CALL_OPERATIONS, Host, SharedHost, lock};
use crate::controls::Layer;
use crate::types::{NativeResult, finite_f32, runtime_error, vec3_arg};
use glam::Quat;
use rhai::{Array, Dynamic, Engine, FLOAT, Map, NativeCallContext};

/// The character API works inside script functions only: top-level statements run again
/// before every call of `setup` and `frame` (Rhai's way of making `const` values visible
/// to functions as `global::NAME`), so an API call there would repeat every frame.
fn in_function(ctx: &NativeCallContext, function: &str) -> NativeResult<()> {
    // Rhai's debugger (registered by the engine to track positions) keeps the stack of
    // calls; at the top level it holds only this native call itself.
    let depth = ctx.debugger().map_or(2, |d| d.call_stack().len());
    if depth <= 1 {
        Err(runtime_error(format!(
            "{function}() can only be called from inside a function (setup, frame or a \
             helper); top-level statements are for const values and fn definitions"
        )))
    } else {
        Ok(())
    }
}

/// Registers the character API on `engine`, bound to `host`.
pub(crate) fn register(engine: &mut Engine, host: &SharedHost) {
    macro_rules! api {
        ($name:literal, |$s:ident $(, $arg:ident)*| -> $ret:ty $body:block) => {{
            let h = host.clone();
            engine.register_fn($name, move |ctx: NativeCallContext, $($arg: Dynamic),*| -> $ret {
                in_function(&ctx, $name)?;
                let mut guard = lock(&h);
                let $s: &mut Host = &mut guard;
                $s.meter.charge(API_CALL_OPERATIONS);
                $body
            });
        }};
        ($name:literal, |$s:ident $(, $arg:ident)*| $body:expr) => {{
            let h = host.clone();
            engine.register_fn($name, move |ctx: NativeCallContext, $($arg: Dynamic),*| {
                in_function(&ctx, $name)?;
                let mut guard = lock(&h);
                let $s: &mut Host = &mut guard;
                $s.meter.charge(API_CALL_OPERATIONS);
                $body
            });
        }};
    }

    // Clip layers.
    api!("play", |s, clip, weight| s
        .play(&clip, &weight, None, false));
    {
        let h = host.clone();
        engine.register_fn(
            "play",
            move |ctx: NativeCallContext, clip: Dynamic, weight: Dynamic, opts: Map| {
                in_function(&ctx, "play")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.play(&clip, &weight, Some(&opts), false)
            },
        );
        let h = host.clone();
        engine.register_fn(
            "play_additive",
            move |ctx: NativeCallContext, clip: Dynamic, weight: Dynamic, opts: Map| {
                in_function(&ctx, "play_additive")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.play(&clip, &weight, Some(&opts), true)
            },
        );
    }
    api!("play_additive", |s, clip, weight| s
        .play(&clip, &weight, None, true));
    api!("retarget", |s, source, clip| s
        .retarget(&source, &clip, None));
    {
        let h = host.clone();
        engine.register_fn(
            "retarget",
            move |ctx: NativeCallContext, source: Dynamic, clip: Dynamic, opts: Map| {
                in_function(&ctx, "retarget")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.retarget(&source, &clip, Some(&opts))
            },
        );
    }
    api!("stop", |s, clip| -> NativeResult<()> {
        let c = s.clip(&clip, "stop")?;
        s.controls.layers.retain(|l| l.clip != c);
        s.layers_changed();
        Ok(())
    });
    api!("set_weight", |s, clip, weight| -> NativeResult<()> {
        let w = finite_f32(&weight, "set_weight: the weight")?;
        let c = s.clip(&clip, "set_weight")?;
        let time = s.time;
        match s.controls.layer_mut(c) {
            Some(l) => {
                if l.additive && !(-1.0..=1.0).contains(&w) {
                    return Err(runtime_error(format!(
                        "set_weight: an additive layer's weight must be in [-1, 1], got {w}"
                    )));
                }
                if !l.additive && w < 0.0 {
                    return Err(runtime_error(format!(
                        "set_weight: the weight must be ≥ 0, got {w}"
                    )));
                }
                l.weight = w;
                l.fade = None;
            }
            None => {
                if w < 0.0 {
                    return Err(runtime_error(format!(
                        "set_weight: the weight must be ≥ 0, got {w}"
                    )));
                }
                s.controls.layers.push(Layer::new(c, w, time));
            }
        }
        s.layers_changed();
        Ok(())
    });
    api!("set_clip_time", |s, clip, time| -> NativeResult<()> {
        let t = finite_f32(&time, "set_clip_time: the time")?;
        s.layer(&clip, "set_clip_time")?.fixed_time = Some(t);
        s.layers_changed();
        Ok(())
    });
    api!("set_speed", |s, clip, speed| -> NativeResult<()> {
        let v = finite_f32(&speed, "set_speed: the speed")?;
        let now = s.time;
        let layer = s.layer(&clip, "set_speed")?;
        // Keep the clip time continuous at the moment of the change.
        let clip_now = (now - layer.start) * layer.speed;
        layer.speed = v;
        layer.start = if v != 0.0 { now - clip_now / v } else { now };
        if v == 0.0 {
            layer.fixed_time = Some(clip_now);
        }
        s.layers_changed();
        Ok(())
    });
    api!("crossfade", |s, from, to, seconds| s
        .crossfade(&from, &to, &seconds, None));
    api!("crossfade", |s, from, to, seconds, start| s.crossfade(
        &from,
        &to,
        &seconds,
        Some(&start)
    ));
    api!("clip_duration", |s, clip| -> NativeResult<FLOAT> {
        let c = s.clip(&clip, "clip_duration")?;
        Ok(FLOAT::from(s.clip_durations[c]))
    });
    api!("clip_weight", |s, clip| -> NativeResult<FLOAT> {
        let c = s.clip(&clip, "clip_weight")?;
        let t = s.time;
        Ok(s.controls
            .layers
            .iter()
            .find(|l| l.clip == c)
            .map_or(0.0, |l| FLOAT::from(l.weight_at(t))))
    });
    {
        let h = host.clone();
        engine.register_fn(
            "clip_names",
            move |ctx: NativeCallContext| -> NativeResult<Array> {
                in_function(&ctx, "clip_names")?;
                let s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.charge(s.clip_names.len() / 4);
                Ok(s.clip_names
                    .iter()
                    .map(|n| Dynamic::from(n.clone()))
                    .collect())
            },
        );
        let h = host.clone();
        engine.register_fn(
            "joint_names",
            move |ctx: NativeCallContext| -> NativeResult<Array> {
                in_function(&ctx, "joint_names")?;
                let s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.charge(s.skeleton.len() / 4);
                Ok(s.skeleton
                    .names()
                    .iter()
                    .map(|n| Dynamic::from(n.clone()))
                    .collect())
            },
        );
    }

    // IK chains.
    api!("chain", |s, name, root, effector| s
        .declare_chain(&name, &root, &effector));
    api!("solver", |s, chain, name| -> NativeResult<()> {
        let name = string_arg(&name, "solver: the solver name")?;
        let solver =
            crate::solve::parse_solver(&name).map_err(|e| runtime_error(format!("solver: {e}")))?;
        let skeleton = s.skeleton.clone();
        let c = s.chain(&chain, "solver")?;
        let joints = skeleton.path(c.root, c.effector).map_or(0, |p| p.len());
        if solver == puppetry_ik::Solver::TwoBone && joints != 3 {
            return Err(runtime_error(format!(
                "solver: two-bone needs a chain of 3 joints (root, middle, effector); chain {:?} has {joints}",
                c.name
            )));
        }
        c.solver = solver;
        Ok(())
    });
    api!("target", |s, chain, position| -> NativeResult<()> {
        let p = vec3_arg(&position, "target: the position")?;
        s.chain(&chain, "target")?.target = Some(p);
        Ok(())
    });
    api!("target_rotation", |s,
                             chain,
                             rotation|
     -> NativeResult<()> {
        let q = quat_arg(&rotation, "target_rotation: the rotation")?;
        s.chain(&chain, "target_rotation")?.target_rotation = Some(q);
        Ok(())
    });
    api!("clear_target", |s, chain| -> NativeResult<()> {
        let c = s.chain(&chain, "clear_target")?;
        c.target = None;
        c.target_rotation = None;
        Ok(())
    });
    api!("ik_weight", |s, chain, weight| -> NativeResult<()> {
        let w = unit_weight(&weight, "ik_weight: the weight")?;
        s.chain(&chain, "ik_weight")?.weight = w;
        Ok(())
    });
    api!("pole", |s, chain, position| -> NativeResult<()> {
        let p = vec3_arg(&position, "pole: the position")?;
        s.chain(&chain, "pole")?.pole = Some(p);
        Ok(())
    });
    api!("ik_iterations", |s, chain, count| -> NativeResult<()> {
        let n = iteration_count(&count)?;
        s.chain(&chain, "ik_iterations")?.iterations = Some(n);
        Ok(())
    });
    api!("ik_tolerance", |s, chain, metres| -> NativeResult<()> {
        let m = tolerance_metres(&metres)?;
        s.chain(&chain, "ik_tolerance")?.tolerance = Some(m);
        Ok(())
    });
    {
        let h = host.clone();
        engine.register_fn(
            "limit",
            move |ctx: NativeCallContext, joint: Dynamic, map: Map| -> NativeResult<()> {
                in_function(&ctx, "limit")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.charge(s.controls.limits.len() / 8);
                let j = s.joint(&joint, "limit")?;
                let kind = parse_limit(&map)?;
                match s.controls.limits.iter_mut().find(|(k, _)| *k == j) {
                    Some(l) => l.1 = kind,
                    None => s.controls.limits.push((j, kind)),
                }
                Ok(())
            },
        );
        let h = host.clone();
        engine.register_fn(
            "look_at",
            move |ctx: NativeCallContext, joint: Dynamic, target: Dynamic, opts: Map| {
                in_function(&ctx, "look_at")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.look_at(&joint, &target, Some(&opts))
            },
        );
    }
    api!("look_at", |s, joint, target| s
        .look_at(&joint, &target, None));
    api!("clear_look_at", |s, joint| -> NativeResult<()> {
        let j = s.joint(&joint, "clear_look_at")?;
        s.controls.look_ats.retain(|l| l.joint != j);
        Ok(())
    });

    // Queries on the FK pose.
    api!("joint_position", |s, joint| -> NativeResult<glam::Vec3> {
        let j = s.joint(&joint, "joint_position")?;
        Ok(s.fk_pose()?.world[j.get()].w_axis.truncate())
    });
    api!("joint_rotation", |s, joint| -> NativeResult<Quat> {
        let j = s.joint(&joint, "joint_rotation")?;
        let (_, r, _) = s.fk_pose()?.world[j.get()].to_scale_rotation_translation();
        Ok(r.normalize())
    });
    api!("joint_local_rotation", |s, joint| -> NativeResult<Quat> {
        let j = s.joint(&joint, "joint_local_rotation")?;
        Ok(s.fk_pose()?.local[j.get()].rotation)
    });
    api!("rest_position", |s, joint| -> NativeResult<glam::Vec3> {
        let j = s.joint(&joint, "rest_position")?;
        // The whole rest pose is computed for one joint.
        s.charge(s.skeleton.len() / 2);
        let rest = puppetry_anim::Frame::rest(&s.skeleton);
        Ok(rest.world[j.get()].w_axis.truncate())
    });
}
