//! Accessor element types and the conversions the glTF spec defines for them.

/// A glTF `componentType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comp {
    I8,
    U8,
    I16,
    U16,
    U32,
    F32,
}

impl Comp {
    pub fn from_code(code: u32) -> Option<Self> {
        Some(match code {
            5120 => Self::I8,
            5121 => Self::U8,
            5122 => Self::I16,
            5123 => Self::U16,
            5125 => Self::U32,
            5126 => Self::F32,
            _ => return None,
        })
    }

    pub const fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::U32 | Self::F32 => 4,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Self::I8 => "BYTE",
            Self::U8 => "UNSIGNED_BYTE",
            Self::I16 => "SHORT",
            Self::U16 => "UNSIGNED_SHORT",
            Self::U32 => "UNSIGNED_INT",
            Self::F32 => "FLOAT",
        }
    }
}

/// `(columns, rows)` of an accessor `type`.
pub fn dims(kind: &str) -> Option<(usize, usize)> {
    Some(match kind {
        "SCALAR" => (1, 1),
        "VEC2" => (1, 2),
        "VEC3" => (1, 3),
        "VEC4" => (1, 4),
        "MAT2" => (2, 2),
        "MAT3" => (3, 3),
        "MAT4" => (4, 4),
        _ => return None,
    })
}

fn le<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0; N];
    for (d, s) in a.iter_mut().zip(b) {
        *d = *s;
    }
    a
}

/// One component as `f32`; normalized integers by the glTF 2.0 formulas
/// (`max(c / 127, -1)`, `c / 255`, `max(c / 32767, -1)`, `c / 65535`).
pub fn to_f32(comp: Comp, normalized: bool, b: &[u8]) -> f32 {
    match (comp, normalized) {
        (Comp::F32, _) => f32::from_le_bytes(le(b)),
        (Comp::I8, true) => (f32::from(i8::from_le_bytes(le(b))) / 127.0).max(-1.0),
        (Comp::U8, true) => f32::from(u8::from_le_bytes(le(b))) / 255.0,
        (Comp::I16, true) => (f32::from(i16::from_le_bytes(le(b))) / 32767.0).max(-1.0),
        (Comp::U16, true) => f32::from(u16::from_le_bytes(le(b))) / 65535.0,
        (Comp::I8, false) => f32::from(i8::from_le_bytes(le(b))),
        (Comp::U8, false) => f32::from(u8::from_le_bytes(le(b))),
        (Comp::I16, false) => f32::from(i16::from_le_bytes(le(b))),
        (Comp::U16, false) => f32::from(u16::from_le_bytes(le(b))),
        (Comp::U32, _) => u32::from_le_bytes(le(b)) as f32,
    }
}

/// One integer component (never called for floats).
pub fn to_u32(comp: Comp, _normalized: bool, b: &[u8]) -> u32 {
    match comp {
        Comp::I8 => i8::from_le_bytes(le(b)) as u8 as u32,
        Comp::U8 => u32::from(u8::from_le_bytes(le(b))),
        Comp::I16 => i16::from_le_bytes(le(b)) as u16 as u32,
        Comp::U16 => u32::from(u16::from_le_bytes(le(b))),
        Comp::U32 => u32::from_le_bytes(le(b)),
        Comp::F32 => 0,
    }
}
