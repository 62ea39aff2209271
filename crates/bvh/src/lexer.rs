//! Tokens of a BVH file with their 1-based line numbers: words split at ASCII whitespace,
//! and `{` / `}` always tokens of their own (so `ROOT Hips{` reads like `ROOT Hips {`).

/// One token and the line it is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Token<'a> {
    pub text: &'a str,
    pub line: usize,
}

/// A cursor over the tokens of a text, with one token of look-ahead.
pub(crate) struct Lexer<'a> {
    rest: &'a str,
    line: usize,
    peeked: Option<Token<'a>>,
}

impl<'a> Lexer<'a> {
    pub fn new(text: &'a str) -> Self {
        Self {
            rest: text,
            line: 1,
            peeked: None,
        }
    }

    /// The line the cursor is on (of the peeked token, if any): where the file ended when
    /// there are no more tokens.
    pub fn line(&self) -> usize {
        self.peeked.map_or(self.line, |t| t.line)
    }

    /// Bytes not yet tokenised (the peeked token excluded): the most values the rest of the
    /// file could hold is about half of it.
    pub fn remaining_bytes(&self) -> usize {
        self.rest.len()
    }

    pub fn peek(&mut self) -> Option<Token<'a>> {
        if self.peeked.is_none() {
            self.peeked = self.scan();
        }
        self.peeked
    }

    pub fn next_token(&mut self) -> Option<Token<'a>> {
        self.peek();
        self.peeked.take()
    }

    fn scan(&mut self) -> Option<Token<'a>> {
        let bytes = self.rest.as_bytes();
        let mut i = 0;
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            if bytes[i] == b'\n' {
                self.line += 1;
            }
            i += 1;
        }
        if i == bytes.len() {
            self.rest = "";
            return None;
        }
        let start = i;
        if matches!(bytes[i], b'{' | b'}') {
            i += 1;
        } else {
            while i < bytes.len()
                && !bytes[i].is_ascii_whitespace()
                && !matches!(bytes[i], b'{' | b'}')
            {
                i += 1;
            }
        }
        // `start` and `i` sit on ASCII bytes or the ends, so both are char boundaries.
        let text = &self.rest[start..i];
        self.rest = &self.rest[i..];
        Some(Token {
            text,
            line: self.line,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn braces_split_and_lines_count() {
        let mut l = Lexer::new("ROOT Hips{\n\n  OFFSET 1 2\t3 }\r\nEnd");
        let got: Vec<(&str, usize)> = std::iter::from_fn(|| l.next_token())
            .map(|t| (t.text, t.line))
            .collect();
        assert_eq!(
            got,
            [
                ("ROOT", 1),
                ("Hips", 1),
                ("{", 1),
                ("OFFSET", 3),
                ("1", 3),
                ("2", 3),
                ("3", 3),
                ("}", 3),
                ("End", 4)
            ]
        );
        assert_eq!(l.line(), 4);
    }

    #[test]
    fn non_ascii_words_stay_whole() {
        let mut l = Lexer::new("Hüfte}");
        assert_eq!(l.next_token().map(|t| t.text), Some("Hüfte"));
        assert_eq!(l.next_token().map(|t| t.text), Some("}"));
        assert_eq!(l.next_token(), None);
    }
}
