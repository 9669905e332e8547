//! Havran's invariants (Havran & Sixta 1999): ray counts of the testing
//! procedure that every correct implementation reproduces, whatever its
//! accelerator.

use serde_json::json;

/// The ray counts of one run of the testing procedure. Fields are added up
/// per thread and merged, so they do not depend on the thread count.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RayStats {
    /// PrimaryRay: eye rays cast.
    pub primary_ray: u64,
    /// UsedIntPrimRay: eye rays that hit an object.
    pub used_int_prim_ray: u64,
    /// ShadowRay: shadow rays cast.
    pub shadow_ray: u64,
    /// UsedIntShadRay: shadow rays that hit an object before the light.
    pub used_int_shad_ray: u64,
    /// Reflection rays cast (part of SecondaryRay).
    pub reflection_ray: u64,
    /// Reflection rays that hit an object.
    pub used_int_refl_ray: u64,
    /// Refraction rays cast (part of SecondaryRay).
    pub refraction_ray: u64,
    /// Refraction rays that hit an object.
    pub used_int_refr_ray: u64,
    /// Transmitting hits below the maximum depth where refraction was
    /// impossible (only the reflection ray was spawned).
    pub total_internal_reflections: u64,
}

impl RayStats {
    /// SecondaryRay: reflection plus refraction rays cast.
    pub fn secondary_ray(&self) -> u64 {
        self.reflection_ray + self.refraction_ray
    }

    /// UsedIntSecRay: secondary rays that hit an object.
    pub fn used_int_sec_ray(&self) -> u64 {
        self.used_int_refl_ray + self.used_int_refr_ray
    }

    /// AllRays = PrimaryRay + ShadowRay + SecondaryRay.
    pub fn all_rays(&self) -> u64 {
        self.primary_ray + self.shadow_ray + self.secondary_ray()
    }

    /// IntersRequired = UsedIntPrimRay + UsedIntShadRay + UsedIntSecRay.
    pub fn inters_required(&self) -> u64 {
        self.used_int_prim_ray + self.used_int_shad_ray + self.used_int_sec_ray()
    }

    /// ScnCoverage = UsedIntPrimRay / PrimaryRay.
    pub fn scene_coverage(&self) -> f64 {
        if self.primary_ray == 0 {
            f64::NAN
        } else {
            self.used_int_prim_ray as f64 / self.primary_ray as f64
        }
    }

    /// Closest-hit queries (eye and secondary rays) and their hits.
    pub fn closest_queries(&self) -> (u64, u64) {
        (
            self.primary_ray + self.secondary_ray(),
            self.used_int_prim_ray + self.used_int_sec_ray(),
        )
    }

    /// Any-hit queries (shadow rays) and their hits.
    pub fn any_queries(&self) -> (u64, u64) {
        (self.shadow_ray, self.used_int_shad_ray)
    }

    /// The sum of two runs (or two threads' shares).
    pub fn add(&mut self, o: &RayStats) {
        self.primary_ray += o.primary_ray;
        self.used_int_prim_ray += o.used_int_prim_ray;
        self.shadow_ray += o.shadow_ray;
        self.used_int_shad_ray += o.used_int_shad_ray;
        self.reflection_ray += o.reflection_ray;
        self.used_int_refl_ray += o.used_int_refl_ray;
        self.refraction_ray += o.refraction_ray;
        self.used_int_refr_ray += o.used_int_refr_ray;
        self.total_internal_reflections += o.total_internal_reflections;
    }

    /// The counts under Havran's names, with the breakdown of the secondary
    /// rays.
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "PrimaryRay": self.primary_ray,
            "UsedIntPrimRay": self.used_int_prim_ray,
            "ScnCoverage": self.scene_coverage(),
            "ShadowRay": self.shadow_ray,
            "UsedIntShadRay": self.used_int_shad_ray,
            "SecondaryRay": self.secondary_ray(),
            "UsedIntSecRay": self.used_int_sec_ray(),
            "ReflectionRay": self.reflection_ray,
            "UsedIntReflRay": self.used_int_refl_ray,
            "RefractionRay": self.refraction_ray,
            "UsedIntRefrRay": self.used_int_refr_ray,
            "TotalInternalReflections": self.total_internal_reflections,
            "AllRays": self.all_rays(),
            "IntersRequired": self.inters_required(),
        })
    }

    /// An aligned text block, one count a line, each line starting with
    /// `indent`.
    pub fn to_text(&self, indent: &str) -> String {
        let rows: [(&str, u64, String); 9] = [
            ("PrimaryRay", self.primary_ray, String::new()),
            (
                "UsedIntPrimRay",
                self.used_int_prim_ray,
                format!("ScnCoverage {:.4}", self.scene_coverage()),
            ),
            ("ShadowRay", self.shadow_ray, String::new()),
            ("UsedIntShadRay", self.used_int_shad_ray, String::new()),
            (
                "SecondaryRay",
                self.secondary_ray(),
                format!(
                    "reflection {}, refraction {}",
                    self.reflection_ray, self.refraction_ray
                ),
            ),
            (
                "UsedIntSecRay",
                self.used_int_sec_ray(),
                format!(
                    "reflection {}, refraction {}",
                    self.used_int_refl_ray, self.used_int_refr_ray
                ),
            ),
            (
                "TotalIntRefl",
                self.total_internal_reflections,
                String::new(),
            ),
            ("AllRays", self.all_rays(), String::new()),
            ("IntersRequired", self.inters_required(), String::new()),
        ];
        let mut s = String::new();
        for (name, v, note) in rows {
            let line = format!("{indent}{name:<16}{v:>12}  {note}");
            s.push_str(line.trim_end());
            s.push('\n');
        }
        s
    }
}

/// The invariants as Havran & Sixta published them (README section 6), for
/// 513 x 513 eye rays and depth 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Published {
    pub scene: &'static str,
    pub used_int_prim_ray: u64,
    pub shadow_ray: u64,
    pub used_int_shad_ray: u64,
    pub secondary_ray: u64,
    pub used_int_sec_ray: u64,
    pub all_rays: u64,
    pub inters_required: u64,
}

/// Havran & Sixta's values; they have none for jacks4 and sombrero2.
pub const HAVRAN_SIXTA_1999: [Published; 8] = [
    published(
        "balls4", 263169, 959244, 285178, 179884, 134368, 1402297, 682715,
    ),
    published(
        "gears4", 245332, 2088012, 1057557, 494338, 365338, 2845519, 1668227,
    ),
    published(
        "lattice12",
        261170,
        1180774,
        943159,
        243210,
        178786,
        1687153,
        1383115,
    ),
    published(
        "mount6", 173685, 361037, 74555, 710436, 472351, 1334642, 720591,
    ),
    published(
        "rings7", 263169, 1077336, 510719, 312879, 175688, 1653384, 949576,
    ),
    published(
        "teapot12", 161546, 406340, 34757, 226235, 67688, 895744, 263991,
    ),
    published("tetra6", 49950, 46262, 5538, 0, 0, 309431, 55488),
    published("tree11", 169907, 1110323, 47506, 0, 0, 1373492, 217413),
];

#[allow(clippy::too_many_arguments)]
const fn published(
    scene: &'static str,
    used_int_prim_ray: u64,
    shadow_ray: u64,
    used_int_shad_ray: u64,
    secondary_ray: u64,
    used_int_sec_ray: u64,
    all_rays: u64,
    inters_required: u64,
) -> Published {
    Published {
        scene,
        used_int_prim_ray,
        shadow_ray,
        used_int_shad_ray,
        secondary_ray,
        used_int_sec_ray,
        all_rays,
        inters_required,
    }
}

/// Havran & Sixta's values for `scene` (`balls4`, ...), if they published any.
pub fn published_for(scene: &str) -> Option<&'static Published> {
    HAVRAN_SIXTA_1999.iter().find(|p| p.scene == scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_values_are_consistent() {
        for p in &HAVRAN_SIXTA_1999 {
            assert_eq!(
                p.all_rays,
                263169 + p.shadow_ray + p.secondary_ray,
                "{}",
                p.scene
            );
            assert_eq!(
                p.inters_required,
                p.used_int_prim_ray + p.used_int_shad_ray + p.used_int_sec_ray,
                "{}",
                p.scene
            );
        }
        assert!(published_for("jacks4").is_none());
        assert_eq!(published_for("tetra6").unwrap().used_int_prim_ray, 49950);
    }

    #[test]
    fn sums() {
        let mut a = RayStats {
            primary_ray: 10,
            used_int_prim_ray: 8,
            shadow_ray: 5,
            used_int_shad_ray: 2,
            reflection_ray: 3,
            used_int_refl_ray: 2,
            refraction_ray: 1,
            used_int_refr_ray: 1,
            total_internal_reflections: 1,
        };
        assert_eq!(a.secondary_ray(), 4);
        assert_eq!(a.all_rays(), 19);
        assert_eq!(a.inters_required(), 13);
        let b = a;
        a.add(&b);
        assert_eq!(a.all_rays(), 38);
        assert_eq!(a.to_json()["IntersRequired"], 26);
    }
}
