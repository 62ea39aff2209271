//! Accessors: validation of type and encoding against what the reference allows, then
//! decoding (strided views, matrix column padding, sparse substitution) to `f32`/`u32`.

use super::buffers::view_of;
use super::{Ctx, R, bounds, fail, finite, invalid};
use crate::accessor::{Comp, dims, to_f32, to_u32};
use crate::error::ImportErrorKind as K;
use glam::{Vec2, Vec3, Vec4};

/// What an accessor holds, after validation.
#[derive(Clone, Copy)]
pub(super) struct Meta {
    pub(super) count: usize,
    pub(super) comps: usize,
    pub(super) comp: Comp,
    pub(super) normalized: bool,
}

pub(super) fn vec3s(v: &[f32]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

pub(super) fn vec4s(v: &[f32]) -> Vec<Vec4> {
    v.chunks_exact(4)
        .map(|c| Vec4::new(c[0], c[1], c[2], c[3]))
        .collect()
}

pub(super) fn vec2s(v: &[f32]) -> Vec<Vec2> {
    v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()
}

/// Allowed component encodings of an attribute: `(component, must be normalized)`;
/// `None` for the normalized flag means either.
pub(super) type Allowed = &'static [(Comp, Option<bool>)];

pub(super) const FLOAT: Allowed = &[(Comp::F32, None)];
pub(super) const POSITION_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::I8, None),
    (Comp::U8, None),
    (Comp::I16, None),
    (Comp::U16, None),
];
pub(super) const NORMAL_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::I8, Some(true)),
    (Comp::I16, Some(true)),
];
pub(super) const DELTA_COMPS: Allowed = &[(Comp::F32, None), (Comp::I8, None), (Comp::I16, None)];
pub(super) const UNORM_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::U8, Some(true)),
    (Comp::U16, Some(true)),
];
pub(super) const ANY_NORM_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::I8, Some(true)),
    (Comp::U8, Some(true)),
    (Comp::I16, Some(true)),
    (Comp::U16, Some(true)),
];
pub(super) const JOINT_COMPS: Allowed = &[(Comp::U8, Some(false)), (Comp::U16, Some(false))];
pub(super) const INDEX_COMPS: Allowed = &[
    (Comp::U8, Some(false)),
    (Comp::U16, Some(false)),
    (Comp::U32, Some(false)),
];

impl<'a> Ctx<'a> {
    /// Validates accessor `index` (referenced from `from`) against the allowed types.
    pub(super) fn meta(
        &self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
    ) -> R<(Meta, usize, usize)> {
        let acc = self.doc.accessors.get(index).ok_or_else(|| {
            fail(
                from,
                K::Index {
                    what: "accessor",
                    index,
                    count: self.doc.accessors.len(),
                },
            )
        })?;
        let ptr = format!("/accessors/{index}");
        let comp = Comp::from_code(acc.component_type).ok_or_else(|| {
            invalid(
                format!("{ptr}/componentType"),
                format!(
                    "componentType {} is not one of 5120, 5121, 5122, 5123, 5125, 5126",
                    acc.component_type
                ),
            )
        })?;
        let (cols, rows) = dims(&acc.kind).ok_or_else(|| {
            invalid(
                format!("{ptr}/type"),
                format!("type {:?} is not SCALAR, VECn or MATn", acc.kind),
            )
        })?;
        if acc.normalized && matches!(comp, Comp::F32 | Comp::U32) {
            return Err(invalid(
                format!("{ptr}/normalized"),
                format!("normalized is not allowed for {}", comp.name()),
            ));
        }
        if !kinds.contains(&acc.kind.as_str()) {
            return Err(invalid(
                from,
                format!(
                    "{what} must be {} but accessor {index} is {}",
                    kinds.join(" or "),
                    acc.kind
                ),
            ));
        }
        let ok = allowed
            .iter()
            .any(|&(c, n)| c == comp && n.is_none_or(|n| n == acc.normalized));
        if !ok {
            let list: Vec<String> = allowed
                .iter()
                .map(|(c, n)| match n {
                    Some(true) => format!("normalized {}", c.name()),
                    Some(false) => format!("unnormalized {}", c.name()),
                    None => c.name().to_owned(),
                })
                .collect();
            return Err(invalid(
                from,
                format!(
                    "{what} must be {} but accessor {index} is {}{}",
                    list.join(", "),
                    if acc.normalized { "normalized " } else { "" },
                    comp.name()
                ),
            ));
        }
        if acc.count == 0 {
            return Err(invalid(
                format!("{ptr}/count"),
                "count 0 (must be at least 1)",
            ));
        }
        let count = usize::try_from(acc.count)
            .ok()
            .filter(|&c| c <= u32::MAX as usize)
            .ok_or_else(|| {
                bounds(
                    format!("{ptr}/count"),
                    format!("count {} is too large", acc.count),
                )
            })?;
        Ok((
            Meta {
                count,
                comps: cols * rows,
                comp,
                normalized: acc.normalized,
            },
            cols,
            rows,
        ))
    }

    /// Decodes an accessor (base data and sparse substitution) after [`Self::meta`].
    pub(super) fn decode<T: Copy + Default>(
        &mut self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
        conv: fn(Comp, bool, &[u8]) -> T,
    ) -> R<(Meta, Vec<T>)> {
        let (meta, cols, rows) = self.meta(index, from, what, kinds, allowed)?;
        let doc = self.doc;
        let acc = doc
            .accessors
            .get(index)
            .ok_or_else(|| invalid(from, "accessor vanished"))?;
        let ptr = format!("/accessors/{index}");
        let csize = meta.comp.size();
        // Matrix columns are padded to 4 bytes.
        let col_stride = if cols > 1 {
            (rows * csize).div_ceil(4) * 4
        } else {
            rows * csize
        };
        let elem = cols * col_stride;
        let total = meta.count * meta.comps;
        let out_bytes = (total as u64).saturating_mul(std::mem::size_of::<T>() as u64);
        let mut out: Vec<T>;
        let draco = if acc.buffer_view.is_none() {
            self.decoded.get(&index)
        } else {
            None
        };
        let view = match (acc.buffer_view, draco) {
            (Some(bv), _) => {
                let (data, stride) = view_of(doc, &self.buffers, bv, &format!("{ptr}/bufferView"))?;
                let stride = stride.unwrap_or(elem);
                if stride < elem {
                    return Err(invalid(
                        format!("/bufferViews/{bv}/byteStride"),
                        format!(
                            "byteStride {stride} is smaller than the {elem}-byte elements of accessor {index}"
                        ),
                    ));
                }
                Some((data, stride, acc.byte_offset, format!("bufferView {bv}")))
            }
            // Decoded from the primitive's KHR_draco_mesh_compression stream: packed.
            (None, Some(bytes)) => Some((&bytes[..], elem, 0, "the Draco stream".to_owned())),
            (None, None) => None,
        };
        match view {
            Some((data, stride, offset, source)) => {
                let budget_ptr = format!("{ptr}/count");
                let needed = (meta.count as u64 - 1)
                    .checked_mul(stride as u64)
                    .and_then(|x| x.checked_add(elem as u64))
                    .and_then(|x| x.checked_add(offset));
                if needed.is_none_or(|n| n > data.len() as u64) {
                    return Err(bounds(
                        ptr,
                        format!(
                            "byteOffset {offset} + count {} × stride {stride} needs {} bytes but {source} has {}",
                            meta.count,
                            needed.map_or_else(|| "more than 2^64".to_owned(), |n| n.to_string()),
                            data.len()
                        ),
                    ));
                }
                self.budget.take(out_bytes, &budget_ptr)?;
                out = Vec::with_capacity(total);
                let offset = offset as usize;
                for i in 0..meta.count {
                    let base = offset + i * stride;
                    for c in 0..cols {
                        for r in 0..rows {
                            let o = base + c * col_stride + r * csize;
                            let b = data.get(o..o + csize).ok_or_else(|| {
                                bounds(&ptr, format!("element {i} is outside {source}"))
                            })?;
                            out.push(conv(meta.comp, meta.normalized, b));
                        }
                    }
                }
            }
            None => {
                if acc.sparse.is_none() {
                    return Err(invalid(
                        ptr,
                        "accessor has neither bufferView nor sparse data (an all-zero attribute is not supported)",
                    ));
                }
                self.budget.take(out_bytes, &format!("{ptr}/count"))?;
                out = vec![T::default(); total];
            }
        }
        if let Some(sp) = &acc.sparse {
            let sptr = format!("{ptr}/sparse");
            if sp.count == 0 || sp.count > meta.count as u64 {
                return Err(invalid(
                    format!("{sptr}/count"),
                    format!("sparse count {} is not in 1..={}", sp.count, meta.count),
                ));
            }
            let n = sp.count as usize;
            let icomp = Comp::from_code(sp.indices.component_type)
                .filter(|c| matches!(c, Comp::U8 | Comp::U16 | Comp::U32))
                .ok_or_else(|| {
                    invalid(
                        format!("{sptr}/indices/componentType"),
                        format!(
                            "componentType {} is not 5121, 5123 or 5125",
                            sp.indices.component_type
                        ),
                    )
                })?;
            let (idata, _) = view_of(
                doc,
                &self.buffers,
                sp.indices.buffer_view,
                &format!("{sptr}/indices/bufferView"),
            )?;
            let (vdata, _) = view_of(
                doc,
                &self.buffers,
                sp.values.buffer_view,
                &format!("{sptr}/values/bufferView"),
            )?;
            let need_i = (n as u64)
                .checked_mul(icomp.size() as u64)
                .and_then(|x| x.checked_add(sp.indices.byte_offset));
            if need_i.is_none_or(|x| x > idata.len() as u64) {
                return Err(bounds(
                    format!("{sptr}/indices"),
                    format!(
                        "byteOffset {} + count {n} × {} bytes is past the {} bytes of bufferView {}",
                        sp.indices.byte_offset,
                        icomp.size(),
                        idata.len(),
                        sp.indices.buffer_view
                    ),
                ));
            }
            let need_v = (n as u64)
                .checked_mul(elem as u64)
                .and_then(|x| x.checked_add(sp.values.byte_offset));
            if need_v.is_none_or(|x| x > vdata.len() as u64) {
                return Err(bounds(
                    format!("{sptr}/values"),
                    format!(
                        "byteOffset {} + count {n} × {elem} bytes is past the {} bytes of bufferView {}",
                        sp.values.byte_offset,
                        vdata.len(),
                        sp.values.buffer_view
                    ),
                ));
            }
            let ioff = sp.indices.byte_offset as usize;
            let voff = sp.values.byte_offset as usize;
            let mut previous: Option<u32> = None;
            for k in 0..n {
                let o = ioff + k * icomp.size();
                let b = idata
                    .get(o..o + icomp.size())
                    .ok_or_else(|| bounds(format!("{sptr}/indices"), "outside its bufferView"))?;
                let target = to_u32(icomp, false, b);
                if previous.is_some_and(|p| target <= p) {
                    return Err(invalid(
                        format!("{sptr}/indices"),
                        format!("sparse index {k} ({target}) is not greater than the one before"),
                    ));
                }
                if target as usize >= meta.count {
                    return Err(bounds(
                        format!("{sptr}/indices"),
                        format!(
                            "sparse index {k} ({target}) is past the accessor's count {}",
                            meta.count
                        ),
                    ));
                }
                previous = Some(target);
                let base = voff + k * elem;
                let mut slot = target as usize * meta.comps;
                for c in 0..cols {
                    for r in 0..rows {
                        let o = base + c * col_stride + r * csize;
                        let b = vdata.get(o..o + csize).ok_or_else(|| {
                            bounds(format!("{sptr}/values"), "outside its bufferView")
                        })?;
                        if let Some(dst) = out.get_mut(slot) {
                            *dst = conv(meta.comp, meta.normalized, b);
                        }
                        slot += 1;
                    }
                }
            }
        }
        Ok((meta, out))
    }

    pub(super) fn floats(
        &mut self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
    ) -> R<(Meta, Vec<f32>)> {
        let (meta, v) = self.decode(index, from, what, kinds, allowed, to_f32)?;
        finite(&format!("/accessors/{index}"), what, &v)?;
        Ok((meta, v))
    }

    pub(super) fn ints(
        &mut self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
    ) -> R<(Meta, Vec<u32>)> {
        self.decode(index, from, what, kinds, allowed, to_u32)
    }
}
