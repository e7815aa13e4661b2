//! Small geometric helpers shared by the pipeline stages: bounds in camera and raster space.

use glam::{Vec2, Vec3};

/// An axis-aligned box in camera space; empty when `min > max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound3 {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Bound3 {
    /// The empty box: the identity of [`Bound3::union`].
    pub const EMPTY: Bound3 = Bound3 {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// The smallest box holding every point.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Bound3 {
        points.into_iter().fold(Bound3::EMPTY, |b, &p| Bound3 {
            min: b.min.min(p),
            max: b.max.max(p),
        })
    }

    /// The smallest box holding both.
    pub fn union(self, other: Bound3) -> Bound3 {
        Bound3 {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// The box grown by `amount` on every side (for displacement bounds).
    pub fn expanded(self, amount: f32) -> Bound3 {
        Bound3 {
            min: self.min - Vec3::splat(amount),
            max: self.max + Vec3::splat(amount),
        }
    }

    /// The eight corners.
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }

    /// Whether every coordinate is finite (a NaN or infinity anywhere makes it unusable).
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }
}

/// An axis-aligned rectangle in raster space (pixels, y down); empty when `min > max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Smallest corner.
    pub min: Vec2,
    /// Largest corner.
    pub max: Vec2,
}

impl Rect {
    /// The empty rectangle: the identity of [`Rect::include`].
    pub const EMPTY: Rect = Rect {
        min: Vec2::splat(f32::INFINITY),
        max: Vec2::splat(f32::NEG_INFINITY),
    };

    /// The rectangle grown by `amount` on every side (a bound widened by a blur radius).
    pub fn expanded(self, amount: f32) -> Rect {
        Rect {
            min: self.min - Vec2::splat(amount),
            max: self.max + Vec2::splat(amount),
        }
    }

    /// The rectangle grown to hold `p`.
    pub fn include(self, p: Vec2) -> Rect {
        Rect {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// Whether the two rectangles share any point.
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
    }

    /// Width times height (0 when empty).
    pub fn area(&self) -> f32 {
        ((self.max.x - self.min.x).max(0.0)) * ((self.max.y - self.min.y).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_union_and_overlap() {
        let b = Bound3::from_points(&[Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 5.0, 0.0)]);
        assert_eq!(b.min, Vec3::new(-1.0, 2.0, 0.0));
        assert_eq!(b.max, Vec3::new(1.0, 5.0, 3.0));
        let r = Rect::EMPTY
            .include(Vec2::new(0.0, 0.0))
            .include(Vec2::new(2.0, 3.0));
        assert_eq!(r.area(), 6.0);
        let s = Rect::EMPTY
            .include(Vec2::new(2.0, 3.0))
            .include(Vec2::new(4.0, 4.0));
        assert!(r.overlaps(&s));
        let t = Rect::EMPTY
            .include(Vec2::new(2.5, 0.0))
            .include(Vec2::new(4.0, 1.0));
        assert!(!r.overlaps(&t));
    }
}
