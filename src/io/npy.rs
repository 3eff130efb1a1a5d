//! NumPy's `.npy` format (version 1.0) for two-dimensional little-endian arrays of
//! `f32` or `f64` in C order: what `numpy.load` reads directly. The header is the magic
//! `\x93NUMPY`, the version, its length and a Python dict literal
//! (`{'descr': '<f4', 'fortran_order': False, 'shape': (rows, columns), }`) padded with
//! spaces and a newline so that the data start at a multiple of 64 bytes.

use super::FileError;
use std::path::Path;

const MAGIC: &[u8] = b"\x93NUMPY\x01\x00";

/// A value type of an array.
pub trait Element: Copy {
    /// NumPy's `descr` of it.
    const DESCR: &'static str;
    /// Its little-endian bytes appended to `out`.
    fn put(self, out: &mut Vec<u8>);
    /// It from its little-endian bytes.
    fn get(bytes: &[u8]) -> Self;
}

impl Element for f32 {
    const DESCR: &'static str = "<f4";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl Element for f64 {
    const DESCR: &'static str = "<f8";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[..8]);
        f64::from_le_bytes(a)
    }
}

/// The `.npy` bytes of the `rows × columns` array `values` (row by row).
pub fn to_npy<T: Element>(rows: usize, columns: usize, values: impl Iterator<Item = T>) -> Vec<u8> {
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': ({rows}, {columns}), }}",
        T::DESCR
    );
    let unpadded = MAGIC.len() + 2 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let size = std::mem::size_of::<T>();
    let mut out = Vec::with_capacity(MAGIC.len() + 2 + header.len() + rows * columns * size);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        v.put(&mut out);
    }
    out
}

/// The array of the `.npy` bytes of the file `path` (which errors name): its
/// `(rows, columns)` and its values row by row. Refused: another format or version,
/// another type than `T`, Fortran order, a shape that is not two-dimensional, and data
/// that are not the shape's size.
pub fn from_npy<T: Element>(
    path: &Path,
    bytes: &[u8],
) -> Result<((usize, usize), Vec<T>), FileError> {
    let bad = |field: &str, message: String| FileError::parse(path, 1, field, message);
    if !bytes.starts_with(MAGIC) || bytes.len() < MAGIC.len() + 2 {
        return Err(bad("magic", "not a NumPy .npy file of version 1.0".into()));
    }
    let length = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let start = 10 + length;
    let header = bytes
        .get(10..start)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("header", "cut short or not text".into()))?;
    let field = |key: &str| {
        let at = header.find(&format!("'{key}':"))? + key.len() + 3;
        Some(header[at..].trim_start())
    };
    let descr = field("descr").unwrap_or("");
    if !descr.starts_with(&format!("'{}'", T::DESCR)) {
        let found = descr.split(',').next().unwrap_or("");
        return Err(bad("descr", format!("{found}; expected '{}'", T::DESCR)));
    }
    if !field("fortran_order").is_some_and(|f| f.starts_with("False")) {
        return Err(bad("fortran_order", "only C order is read".into()));
    }
    let shape = field("shape")
        .and_then(|s| s.strip_prefix('('))
        .and_then(|s| s.split(')').next())
        .unwrap_or("");
    let dims: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| bad("shape", format!("({shape}) is not a shape")))?;
    let [rows, columns] = dims[..] else {
        return Err(bad("shape", format!("({shape}): expected two dimensions")));
    };
    let size = std::mem::size_of::<T>();
    let data = &bytes[start.min(bytes.len())..];
    let want = rows.checked_mul(columns).and_then(|n| n.checked_mul(size));
    if want != Some(data.len()) {
        let message = format!(
            "{} data bytes for a ({rows}, {columns}) array of {size}-byte values",
            data.len()
        );
        return Err(bad("data", message));
    }
    Ok((
        (rows, columns),
        data.chunks_exact(size).map(T::get).collect(),
    ))
}

/// Reads the `.npy` file `path`.
pub fn read_npy<T: Element>(path: &Path) -> Result<((usize, usize), Vec<T>), FileError> {
    let bytes = super::read_bytes(path)?;
    from_npy(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_round_trip_with_a_64_byte_aligned_header() {
        let values = [1.5f32, -2.0, 0.25, 7.0, 8.0, f32::MAX];
        let bytes = to_npy(2, 3, values.iter().copied());
        let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header) % 64, 0);
        assert_eq!(bytes.len(), 10 + header + 6 * 4);
        let text = std::str::from_utf8(&bytes[10..10 + header]).unwrap();
        assert!(text.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(text.ends_with('\n'));
        let p = Path::new("a.npy");
        assert_eq!(
            from_npy::<f32>(p, &bytes).unwrap(),
            ((2, 3), values.to_vec())
        );
        let wide = to_npy(1, 2, [0.1f64, 1e308].into_iter());
        assert_eq!(
            from_npy::<f64>(p, &wide).unwrap(),
            ((1, 2), vec![0.1, 1e308])
        );
    }

    #[test]
    fn other_types_shapes_and_cut_data_are_refused_by_field() {
        let p = Path::new("a.npy");
        let bytes = to_npy(2, 2, [1.0f32; 4].into_iter());
        let e = from_npy::<f64>(p, &bytes).unwrap_err().to_string();
        assert_eq!(e, "a.npy:1: descr: '<f4'; expected '<f8'");
        let e = from_npy::<f32>(p, &bytes[..bytes.len() - 1])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "a.npy:1: data: 15 data bytes for a (2, 2) array of 4-byte values"
        );
        let e = from_npy::<f32>(p, b"not numpy").unwrap_err().to_string();
        assert!(e.contains("magic"), "{e}");
        let header = b"{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }";
        let mut one = [&bytes[..10], header.as_slice()].concat();
        one[8] = header.len() as u8;
        one.extend_from_slice(&[0u8; 16]);
        let e = from_npy::<f32>(p, &one).unwrap_err().to_string();
        assert_eq!(e, "a.npy:1: shape: (4,): expected two dimensions");
    }
}
