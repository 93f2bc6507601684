//! Text cut into pieces at line ends, so that a large OBJ or ASCII PLY is parsed on every core.

use std::ops::Range;

/// The most bytes in one piece: small enough that the last pieces, parsed while the other cores
/// have nothing left, are short (the TAM is made beside the parse and frees its core late), and
/// that a progress bar moves along a large file; a piece costs a few vectors, so it stays large
/// enough to be worth a task.
pub(super) const PIECE_BYTES: usize = 4 << 20;

/// How many pieces to cut `len` bytes into: four a thread at least, and pieces of at most
/// [`PIECE_BYTES`].
pub(super) fn piece_count(len: usize) -> usize {
    (4 * rayon::current_num_threads()).max(len.div_ceil(PIECE_BYTES))
}

/// `bytes` cut into at most `count` consecutive pieces, as byte ranges, each but the last ending
/// at a line end. A line for which `continues` holds (its text, without the line end) is joined to
/// the next one: no piece ends after it.
pub(super) fn pieces_at_line_ends(
    bytes: &[u8],
    count: usize,
    continues: impl Fn(&[u8]) -> bool,
) -> Vec<Range<usize>> {
    let mut pieces = Vec::with_capacity(count);
    let mut start = 0;
    for k in 1..count {
        let mut end = (bytes.len() * k / count).max(start);
        loop {
            match bytes[end..].iter().position(|&b| b == b'\n') {
                None => {
                    end = bytes.len();
                    break;
                }
                Some(i) => end += i + 1,
            }
            let line = &bytes[..end - 1];
            if !continues(line.strip_suffix(b"\r").unwrap_or(line)) {
                break;
            }
        }
        pieces.push(start..end);
        start = end;
        if start == bytes.len() {
            return pieces;
        }
    }
    pieces.push(start..bytes.len());
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_cover_the_text_and_end_at_line_ends() {
        let text = b"a 1\nb 2 \\\nc 3\r\nd 4\ne";
        for count in 1..8 {
            let pieces = pieces_at_line_ends(text, count, |line| line.ends_with(b"\\"));
            assert_eq!(pieces.first().unwrap().start, 0);
            assert_eq!(pieces.last().unwrap().end, text.len());
            for pair in pieces.windows(2) {
                assert_eq!(pair[0].end, pair[1].start);
                assert_eq!(text[pair[0].end - 1], b'\n', "{count}: {pieces:?}");
                // Never between the continued line and the next.
                assert_ne!(pair[0].end, 10, "{count}: {pieces:?}");
            }
        }
    }
}
