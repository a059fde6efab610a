//! Places in a file: byte offsets turned into the 1-based lines and columns (in characters)
//! that every reader's errors give, and the UTF-8 check of the readers that take raw bytes.

/// The 1-based line and column (in characters) of byte offset `pos` of `src`.
pub(crate) fn line_col(src: &str, pos: usize) -> (usize, usize) {
    let mut pos = pos.min(src.len());
    while !src.is_char_boundary(pos) {
        pos -= 1;
    }
    let before = &src.as_bytes()[..pos];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = src[line_start..pos].chars().count() + 1;
    (line, column)
}

/// `bytes` as text, or the line and column (1-based, in characters) of the first byte that
/// is not UTF-8: the one check of every reader that takes raw bytes.
pub(crate) fn utf8(bytes: &[u8]) -> Result<&str, (usize, usize)> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or("");
        line_col(good, good.len())
    })
}
