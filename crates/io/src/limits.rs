/// Size limits that readers check before allocating, so a hostile file cannot exhaust memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest file read, in bytes.
    pub max_file_bytes: u64,
    /// Largest number of vertices (or of any one element count in a header).
    pub max_vertices: u64,
    /// Largest number of faces.
    pub max_faces: u64,
    /// Largest number of corners of one polygon.
    pub max_face_corners: u64,
    /// Largest image, in pixels (`width × height`).
    pub max_pixels: u64,
}

impl Limits {
    /// 4 GiB files, 100 M vertices and faces, 1 M corners per polygon, 400 M pixels.
    pub const DEFAULT: Limits = Limits {
        max_file_bytes: 4 << 30,
        max_vertices: 100_000_000,
        max_faces: 100_000_000,
        max_face_corners: 1_000_000,
        max_pixels: 400_000_000,
    };

    /// These limits with another vertex and face limit.
    #[must_use]
    pub const fn with_max_elements(mut self, n: u64) -> Limits {
        self.max_vertices = n;
        self.max_faces = n;
        self
    }

    /// These limits with another file-size limit.
    #[must_use]
    pub const fn with_max_file_bytes(mut self, n: u64) -> Limits {
        self.max_file_bytes = n;
        self
    }

    /// These limits with another pixel-count limit.
    #[must_use]
    pub const fn with_max_pixels(mut self, n: u64) -> Limits {
        self.max_pixels = n;
        self
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}
