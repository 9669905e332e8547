//! The rendered image and its binary PPM (P6) file, written whole or not
//! at all.

use std::path::Path;

use crate::error::Result;

/// An 8-bit RGB image, rows from the top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height * 3` bytes, row by row, R G B.
    pub rgb: Vec<u8>,
}

impl Image {
    /// The P6 file: header `P6\n<w> <h>\n255\n`, then the pixels.
    pub fn to_ppm(&self) -> Vec<u8> {
        let mut out = format!("P6\n{} {}\n255\n", self.width, self.height).into_bytes();
        out.extend_from_slice(&self.rgb);
        out
    }

    /// Writes the P6 file to `path` whole or not at all.
    pub fn write_ppm(&self, path: &Path) -> Result<()> {
        crate::report::write_whole(path, &self.to_ppm())
    }

    /// The pixel at `(x, y)`, `y = 0` at the top.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p6_layout() {
        let img = Image {
            width: 2,
            height: 1,
            rgb: vec![1, 2, 3, 4, 5, 6],
        };
        assert_eq!(
            img.to_ppm(),
            b"P6\n2 1\n255\n\x01\x02\x03\x04\x05\x06".to_vec()
        );
        assert_eq!(img.pixel(1, 0), [4, 5, 6]);
        let dir = std::env::temp_dir().join(format!("rsa_ppm_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.ppm");
        img.write_ppm(&p).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), img.to_ppm());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(img.write_ppm(Path::new("/nonexistent-dir/x.ppm")).is_err());
    }
}
