//! Scanning helpers shared by the text formats: whitespace-separated tokens, each with its 1-based
//! line number so every error can say where it is.

/// Whitespace-separated tokens of a byte buffer, tracking the line each token is on.
#[derive(Clone)]
pub(crate) struct Tokens<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
    /// The byte that starts a comment running to the end of its line, if the format has one.
    comment: Option<u8>,
}

impl<'a> Tokens<'a> {
    /// Tokens of `data`, whose first byte is on line `first_line`.
    pub(crate) fn new(data: &'a [u8], first_line: usize) -> Self {
        Self {
            data,
            pos: 0,
            line: first_line,
            comment: None,
        }
    }

    /// The same, with `marker` starting a comment to the end of its line, also inside a token
    /// (`0#red` is the token `0`).
    pub(crate) fn with_comments(data: &'a [u8], first_line: usize, marker: u8) -> Self {
        Self {
            comment: Some(marker),
            ..Self::new(data, first_line)
        }
    }

    fn is_separator(&self, b: u8) -> bool {
        b.is_ascii_whitespace() || Some(b) == self.comment
    }

    /// The next token and its line, or `None` at the end of the data.
    pub(crate) fn next_token(&mut self) -> Option<(&'a [u8], usize)> {
        while let Some(&b) = self.data.get(self.pos) {
            if Some(b) == self.comment {
                self.skip_comment();
                continue;
            }
            if !b.is_ascii_whitespace() {
                break;
            }
            self.newline(b);
            self.pos += 1;
        }
        if self.pos >= self.data.len() {
            return None;
        }
        Some((self.take_token(), self.line))
    }

    /// The token starting at the current byte (up to the next separator or the end), moving past it.
    #[inline]
    fn take_token(&mut self) -> &'a [u8] {
        let start = self.pos;
        while self
            .data
            .get(self.pos)
            .is_some_and(|&b| !self.is_separator(b))
        {
            self.pos += 1;
        }
        &self.data[start..self.pos]
    }

    /// Moves to the newline that ends the current comment (not past it).
    fn skip_comment(&mut self) {
        while self.data.get(self.pos).is_some_and(|&b| b != b'\n') {
            self.pos += 1;
        }
    }

    /// The tokens left on the current line, then moves past its end: the rest of a record whose
    /// trailing values (colours, normals) the reader does not use.
    pub(crate) fn rest_of_line(&mut self) -> Vec<&'a [u8]> {
        let mut rest = Vec::new();
        loop {
            while let Some(&b) = self.data.get(self.pos) {
                if b == b'\n' || !(b.is_ascii_whitespace() || Some(b) == self.comment) {
                    break;
                }
                if Some(b) == self.comment {
                    self.skip_comment();
                } else {
                    self.pos += 1;
                }
            }
            match self.data.get(self.pos) {
                None => return rest,
                Some(b'\n') => {
                    self.newline(b'\n');
                    self.pos += 1;
                    return rest;
                }
                Some(_) => rest.push(self.take_token()),
            }
        }
    }

    /// Skips the rest of the current line (used for free text such as an STL solid's name).
    pub(crate) fn skip_line(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            self.newline(b);
            self.pos += 1;
            if b == b'\n' {
                return;
            }
        }
    }

    /// Counts a newline at `pos`, except the file's final one: at the end of the data the
    /// scanner stays on the last line, which is where an "ends before" error belongs.
    fn newline(&mut self, b: u8) {
        if b == b'\n' && self.pos + 1 < self.data.len() {
            self.line += 1;
        }
    }

    /// The line the scanner is on (where the data ended, once it has).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// Bytes not yet scanned: an upper bound on how many more tokens can come.
    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

/// Parses a token as a finite-or-not `f64` (the mesh checks finiteness and names the vertex).
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// Parses a token as an integer.
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A token for an error message: lossy, and cut short if long.
pub(crate) fn show(token: &[u8]) -> String {
    let s = String::from_utf8_lossy(token);
    if s.chars().count() > 32 {
        let cut: String = s.chars().take(32).collect();
        format!("{cut}…")
    } else {
        s.into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_track_lines() {
        let mut t = Tokens::new(b"a b\n\n  c\r\nd", 1);
        let got: Vec<_> = std::iter::from_fn(|| t.next_token())
            .map(|(s, l)| (String::from_utf8_lossy(s).into_owned(), l))
            .collect();
        assert_eq!(
            got,
            [("a", 1), ("b", 1), ("c", 3), ("d", 4)].map(|(s, l)| (s.to_string(), l))
        );
    }
}
