use glam::DVec3;

/// An axis-aligned bounding box, `min ≤ max` componentwise when not [empty](Aabb::EMPTY).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The smallest corner.
    pub min: DVec3,
    /// The largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box: `min = +∞`, `max = −∞`; growing it by a point gives that point.
    pub const EMPTY: Aabb = Aabb { min: DVec3::INFINITY, max: DVec3::NEG_INFINITY };

    /// The smallest box holding every point; [`Aabb::EMPTY`] for none.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a DVec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, |b, p| b.grow(*p))
    }

    /// This box grown to hold `p`.
    #[must_use]
    pub fn grow(self, p: DVec3) -> Aabb {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }

    /// Whether the box holds no point.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    /// `max − min` (zero for an empty box).
    pub fn size(&self) -> DVec3 {
        if self.is_empty() { DVec3::ZERO } else { self.max - self.min }
    }

    /// The centre `(min + max) / 2`.
    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    /// Length of the diagonal, `|max − min|`.
    pub fn diagonal(&self) -> f64 {
        self.size().length()
    }

    /// Whether `p` lies inside or on the boundary.
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aabb_from_points_is_tight() {
        let pts = [DVec3::new(1.0, -2.0, 3.0), DVec3::new(-1.0, 4.0, 0.5)];
        let b = Aabb::from_points(&pts);
        assert_eq!(b.min, DVec3::new(-1.0, -2.0, 0.5));
        assert_eq!(b.max, DVec3::new(1.0, 4.0, 3.0));
        assert!(b.contains(DVec3::new(0.0, 0.0, 1.0)));
        assert!(!b.contains(DVec3::new(0.0, 5.0, 1.0)));
        assert!(Aabb::EMPTY.is_empty());
        assert_eq!(Aabb::EMPTY.size(), DVec3::ZERO);
    }
}
