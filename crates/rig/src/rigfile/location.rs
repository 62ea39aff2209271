//! Places in a rig file: [`Location`] (1-based line and column) and [`LineIndex`], which
//! finds the location of many byte offsets in one text without rescanning it.

/// A place in a rig file, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Location {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl Location {
    /// The line and column of byte `offset` in `text` (clamped to the text).
    #[must_use]
    pub fn of_offset(text: &str, offset: usize) -> Self {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = text[line_start..offset].chars().count() + 1;
        Self { line, column }
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// Line and column of byte offsets in one text in `O(log n + BLOCK)` each, where
/// [`Location::of_offset`] scans from the start: a file has one location per entry, and
/// 10,000 entries in a 4 MiB file would scan it 10,000 times.
pub(super) struct LineIndex<'a> {
    text: &'a str,
    /// Newlines before each block's first byte.
    newlines: Vec<usize>,
    /// Characters (bytes that are not UTF-8 continuation bytes) before each block.
    chars: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    const BLOCK: usize = 1024;

    pub(super) fn new(text: &'a str) -> Self {
        let blocks = text.len() / Self::BLOCK + 1;
        let (mut newlines, mut chars) = (Vec::with_capacity(blocks), Vec::with_capacity(blocks));
        let (mut n, mut c) = (0, 0);
        for block in text.as_bytes().chunks(Self::BLOCK) {
            newlines.push(n);
            chars.push(c);
            n += block.iter().filter(|&&b| b == b'\n').count();
            c += block.iter().filter(|&&b| !is_continuation(b)).count();
        }
        if newlines.len() < blocks {
            newlines.push(n);
            chars.push(c);
        }
        Self {
            text,
            newlines,
            chars,
        }
    }

    fn block(&self, k: usize) -> &'a [u8] {
        let start = k * Self::BLOCK;
        &self.text.as_bytes()[start..(start + Self::BLOCK).min(self.text.len())]
    }

    /// Characters before byte `x`.
    fn chars_before(&self, x: usize) -> usize {
        let k = x / Self::BLOCK;
        let head = &self.text.as_bytes()[k * Self::BLOCK..x];
        self.chars[k] + head.iter().filter(|&&b| !is_continuation(b)).count()
    }

    /// As [`Location::of_offset`].
    pub(super) fn locate(&self, offset: usize) -> Location {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let k = offset / Self::BLOCK;
        let head = &self.text.as_bytes()[k * Self::BLOCK..offset];
        let before = self.newlines[k];
        let line = before + head.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = match head.iter().rposition(|&b| b == b'\n') {
            Some(i) => k * Self::BLOCK + i + 1,
            None if before == 0 => 0,
            None => {
                // The block holding newline number `before` (from 1): the last one with
                // fewer newlines before it.
                let j = self.newlines.partition_point(|&n| n < before) - 1;
                let i = self.block(j).iter().rposition(|&b| b == b'\n').unwrap_or(0);
                j * Self::BLOCK + i + 1
            }
        };
        Location {
            line,
            column: self.chars_before(offset) - self.chars_before(line_start) + 1,
        }
    }
}

fn is_continuation(b: u8) -> bool {
    b & 0xC0 == 0x80
}

#[cfg(test)]
mod tests {
    use super::{LineIndex, Location};

    #[test]
    fn line_index_agrees_with_of_offset_everywhere() {
        let long_line = "é".repeat(1500);
        let texts = [
            String::new(),
            "a".to_owned(),
            "\n\n\n".to_owned(),
            format!("{long_line}\nab\n{long_line}x"),
            format!("{}\n{long_line}", "x\n".repeat(700)),
            format!("# ü\n{}\n\n{}", "y".repeat(3000), "€\n".repeat(400)),
        ];
        for text in &texts {
            let index = LineIndex::new(text);
            for offset in 0..=text.len() + 2 {
                assert_eq!(
                    index.locate(offset),
                    Location::of_offset(text, offset),
                    "offset {offset} of a {}-byte text",
                    text.len()
                );
            }
        }
    }
}
