//! Scanning helpers shared by the text formats: whitespace-separated tokens and physical lines, each
//! with its 1-based line number so every error can say where it is.

/// Whitespace-separated tokens of a byte buffer, tracking the line each token is on.
#[derive(Clone)]
pub(crate) struct Tokens<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// Tokens of `data`, whose first byte is on line `first_line`.
    pub(crate) fn new(data: &'a [u8], first_line: usize) -> Self {
        Self {
            data,
            pos: 0,
            line: first_line,
        }
    }

    /// The next token and its line, or `None` at the end of the data.
    pub(crate) fn next_token(&mut self) -> Option<(&'a [u8], usize)> {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            self.newline(b);
            self.pos += 1;
        }
        if self.pos >= self.data.len() {
            return None;
        }
        let start = self.pos;
        while self
            .data
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        Some((&self.data[start..self.pos], self.line))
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

/// Physical lines of `data` with their 1-based numbers, without the `\n` or `\r\n` ending.
pub(crate) fn lines(data: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let trailing_newline = data.last() == Some(&b'\n');
    let mut all = data.split(|&b| b == b'\n');
    let count = data.iter().filter(|&&b| b == b'\n').count() + usize::from(!trailing_newline);
    (1..=count).map(move |n| {
        let line = all.next().unwrap_or_default();
        (n, line.strip_suffix(b"\r").unwrap_or(line))
    })
}

/// Number of lines in `data` (a last line without a newline counts).
pub(crate) fn line_count(data: &[u8]) -> usize {
    let newlines = data.iter().filter(|&&b| b == b'\n').count();
    newlines + usize::from(data.last().is_some_and(|&b| b != b'\n'))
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

    #[test]
    fn lines_are_numbered_and_stripped() {
        let got: Vec<_> = lines(b"x\r\ny\n\nz").collect();
        assert_eq!(
            got,
            vec![
                (1, &b"x"[..]),
                (2, &b"y"[..]),
                (3, &b""[..]),
                (4, &b"z"[..])
            ]
        );
        assert_eq!(lines(b"x\n").count(), 1);
        assert_eq!(line_count(b"x\n"), 1);
        assert_eq!(line_count(b"x\ny"), 2);
        assert_eq!(line_count(b""), 0);
    }
}
