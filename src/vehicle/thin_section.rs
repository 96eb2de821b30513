//! Thin-section analysis of the main wing: stiffness and mass per unit length of a spanwise section
//! made of the membrane strip, the veins crossing it and the membrane sleeve wrapped on the
//! leading-edge rod, about the rod axis (the beam's reference line).
//!
//! Each part is a thin rectangle (or the thin circular sleeve) with its own modulus, shear modulus
//! and density; the section's properties are the sums of docs/physics.md §8, taken about the reference
//! point with the parallel-axis terms, so axial–bending coupling (the tension centre behind the rod)
//! and the mass-centre offset come out as off-diagonal terms instead of being dropped:
//!
//! ```text
//! ε = ε₁ + z κ₂ − y κ₃                      (y chordwise from the rod, z normal)
//! EA = Σ E A,  ES_y = Σ E A y,  ES_z = Σ E A z
//! EI₂ = Σ E (I_zz + A z²) (flap),  EI₃ = Σ E (I_yy + A y²) (lag),  EI₂₃ = Σ E A y z
//! GJ = Σ G w t³/3 (open strips) + G 4A²t/perimeter (closed sleeve)
//! ```
//!
//! The trapeze terms (`WagnerTerms`: ∫E r², ∫E r² y, ∫E r² z, ∫E r⁴ about the rod axis) come from
//! the same parts; for a membrane hinged at its leading edge they, not GJ, set how far the wing
//! twists under load (r reaches the whole chord).
//!
//! Shear stiffnesses are G A with the thin-strip factor 5/6. This is the closed-form replacement
//! for VABS the paper used (docs/physics.md §8): exact for the idealised thin parts, blind to warping
//! coupling and to the membrane's wrinkling.

use nalgebra::{Matrix3, Matrix6, Vector6};

use crate::solver::model::{NodeInertia, Section, WagnerTerms};

/// An isotropic (or, for veins, along-the-fibre) material in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub modulus_pa: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus_pa: f64,
    /// Density ρ, kg/m³.
    pub density_kg_m3: f64,
}

/// A thin rectangular part of the section: centred at (y, z), `width_m` along the chord and
/// `thickness_m` normal to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Chordwise position y of the centre from the reference point, m.
    pub y_m: f64,
    /// Normal position z of the centre from the reference point, m.
    pub z_m: f64,
    /// Width along the chord, m.
    pub width_m: f64,
    /// Thickness normal to the chord, m.
    pub thickness_m: f64,
    /// Material of the part.
    pub material: Material,
}

/// The membrane wrapped around the rod: a closed thin circle of mean radius `radius_m` centred on
/// the reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sleeve {
    /// Mean radius, m.
    pub radius_m: f64,
    /// Wall thickness, m.
    pub thickness_m: f64,
    /// Material of the sleeve.
    pub material: Material,
}

/// Stiffness and mass per unit length about the reference point (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SectionProperties {
    /// Axial stiffness EA, N.
    pub ea: f64,
    /// ES_y = Σ E A y: EA times the tension centre's y, N·m.
    pub es_y: f64,
    /// ES_z = Σ E A z: EA times the tension centre's z, N·m.
    pub es_z: f64,
    /// Transverse shear stiffness along the chord, N.
    pub ga_chord: f64,
    /// Transverse shear stiffness along the normal, N.
    pub ga_normal: f64,
    /// St-Venant torsional stiffness GJ, N·m².
    pub gj: f64,
    /// Bending stiffness about the chord axis (flap, EI₂), about the reference point, N·m².
    pub ei_flap: f64,
    /// Bending stiffness about the normal (lag, EI₃), about the reference point, N·m².
    pub ei_lag: f64,
    /// Product of the bending stiffness EI₂₃ = Σ E A y z, N·m².
    pub ei_coupling: f64,
    /// Mass per unit length, kg/m.
    pub mass_per_length: f64,
    /// Chordwise position y of the mass centre from the reference point, m.
    pub mass_centre_y: f64,
    /// Normal position z of the mass centre from the reference point, m.
    pub mass_centre_z: f64,
    /// ∫ρz² dA about the reference point (mass moment per length), kg·m.
    pub inertia_zz: f64,
    /// ∫ρy² dA about the reference point, kg·m.
    pub inertia_yy: f64,
    /// ∫ρyz dA about the reference point, kg·m.
    pub inertia_yz: f64,
    /// Trapeze integrals about the rod axis: ∫E r² (N·m²), ∫E r² y and ∫E r² z (N·m³),
    /// ∫E r⁴ (N·m⁴).
    pub wagner: WagnerTerms,
}

const SHEAR_FACTOR: f64 = 5.0 / 6.0;

impl SectionProperties {
    /// Sums the parts.
    pub fn of(strips: &[Strip], sleeve: Option<&Sleeve>) -> Self {
        let mut p = Self::default();
        let (mut mass_y, mut mass_z) = (0.0, 0.0);
        for s in strips {
            let (e, g, rho) = (
                s.material.modulus_pa,
                s.material.shear_modulus_pa,
                s.material.density_kg_m3,
            );
            let area = s.width_m * s.thickness_m;
            let own_yy = s.thickness_m * s.width_m.powi(3) / 12.0;
            let own_zz = s.width_m * s.thickness_m.powi(3) / 12.0;
            p.ea += e * area;
            p.es_y += e * area * s.y_m;
            p.es_z += e * area * s.z_m;
            p.ga_chord += SHEAR_FACTOR * g * area;
            p.ga_normal += SHEAR_FACTOR * g * area;
            p.gj += g * s.width_m * s.thickness_m.powi(3) / 3.0;
            p.ei_flap += e * (own_zz + area * s.z_m * s.z_m);
            p.ei_lag += e * (own_yy + area * s.y_m * s.y_m);
            p.ei_coupling += e * area * s.y_m * s.z_m;
            p.mass_per_length += rho * area;
            mass_y += rho * area * s.y_m;
            mass_z += rho * area * s.z_m;
            p.inertia_zz += rho * (own_zz + area * s.z_m * s.z_m);
            p.inertia_yy += rho * (own_yy + area * s.y_m * s.y_m);
            p.inertia_yz += rho * area * s.y_m * s.z_m;
            // Exact integrals along the strip's width (thin in z): r² = u² + z², u the chordwise
            // coordinate.
            let z2 = s.z_m * s.z_m;
            let (lo, hi) = (s.y_m - 0.5 * s.width_m, s.y_m + 0.5 * s.width_m);
            let span = |f: &dyn Fn(f64) -> f64| f(hi) - f(lo);
            let r2 = s.thickness_m * span(&|u| u.powi(3) / 3.0 + z2 * u);
            p.wagner.b += e * r2;
            p.wagner.b_z += e * r2 * s.z_m;
            p.wagner.b_y += e * s.thickness_m * span(&|u| u.powi(4) / 4.0 + 0.5 * z2 * u * u);
            p.wagner.d += e
                * s.thickness_m
                * span(&|u| u.powi(5) / 5.0 + 2.0 * z2 * u.powi(3) / 3.0 + z2 * z2 * u);
        }
        if let Some(s) = sleeve {
            let (e, g, rho) = (
                s.material.modulus_pa,
                s.material.shear_modulus_pa,
                s.material.density_kg_m3,
            );
            let (r, t) = (s.radius_m, s.thickness_m);
            let area = 2.0 * std::f64::consts::PI * r * t;
            // Thin ring: I_yy = I_zz = π r³ t about its centre; Bredt: GJ = 4 G (π r²)² t / (2π r).
            let own = std::f64::consts::PI * r.powi(3) * t;
            p.ea += e * area;
            // A closed thin circle carries half its area in each transverse shear direction.
            p.ga_chord += 0.5 * g * area;
            p.ga_normal += 0.5 * g * area;
            p.gj += 2.0 * std::f64::consts::PI * g * r.powi(3) * t;
            p.ei_flap += e * own;
            p.ei_lag += e * own;
            p.mass_per_length += rho * area;
            p.inertia_zz += rho * own;
            p.inertia_yy += rho * own;
            p.wagner.b += e * area * r * r;
            p.wagner.d += e * area * r.powi(4);
        }
        if p.mass_per_length > 0.0 {
            p.mass_centre_y = mass_y / p.mass_per_length;
            p.mass_centre_z = mass_z / p.mass_per_length;
        }
        p
    }

    /// Mass per length, its first moment m(0, y_c, z_c) and the inertia per length about the
    /// reference point, section frame: ϱ = tr(Q)I − Q with Q = ∫ρqqᵀ over the section
    /// (q = (0, y, z)).
    pub fn inertia_per_length(&self) -> NodeInertia {
        let m = self.mass_per_length;
        NodeInertia {
            mass: m,
            first_moment: nalgebra::Vector3::new(0.0, self.mass_centre_y, self.mass_centre_z) * m,
            inertia: Matrix3::new(
                self.inertia_yy + self.inertia_zz,
                0.0,
                0.0,
                0.0,
                self.inertia_zz,
                -self.inertia_yz,
                0.0,
                -self.inertia_yz,
                self.inertia_yy,
            ),
        }
    }

    /// The beam section: 6×6 stiffness in the strain ordering (axial, shear along the chord, shear
    /// normal, twist, bending about the chord axis, bending about the normal) with section axis 2
    /// along the chord and 3 along the normal, the 6×6 mass about the reference point, and
    /// stiffness-proportional damping `damping_s` on all six strain rates.
    pub fn to_section(&self, damping_s: f64) -> Section {
        let mut k = Matrix6::zeros();
        k[(0, 0)] = self.ea;
        k[(1, 1)] = self.ga_chord;
        k[(2, 2)] = self.ga_normal;
        k[(3, 3)] = self.gj;
        k[(4, 4)] = self.ei_flap;
        k[(5, 5)] = self.ei_lag;
        // N = EA ε₁ + ES_z κ₂ − ES_y κ₃, M₂ = ES_z ε₁ + EI₂ κ₂ − EI₂₃ κ₃, M₃ = −ES_y ε₁ − EI₂₃ κ₂ + EI₃ κ₃.
        k[(0, 4)] = self.es_z;
        k[(4, 0)] = self.es_z;
        k[(0, 5)] = -self.es_y;
        k[(5, 0)] = -self.es_y;
        k[(4, 5)] = -self.ei_coupling;
        k[(5, 4)] = -self.ei_coupling;
        let per_length = self.inertia_per_length();
        let eta_t = crate::solver::lie::skew(&per_length.first_moment);
        let mut mass = Matrix6::zeros();
        mass.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * per_length.mass));
        mass.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-eta_t));
        mass.fixed_view_mut::<3, 3>(3, 0).copy_from(&eta_t);
        mass.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&per_length.inertia);
        Section {
            stiffness: k,
            mass,
            damping_s: Vector6::repeat(damping_s),
            wagner: (self.wagner.d > 0.0).then_some(self.wagner),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PET: Material = Material {
        modulus_pa: 4e9,
        shear_modulus_pa: 1.45e9,
        density_kg_m3: 1400.0,
    };
    const CARBON: Material = Material {
        modulus_pa: 70e9,
        shear_modulus_pa: 5e9,
        density_kg_m3: 1550.0,
    };

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    /// A lone rectangle b × t centred at the reference point: EA = Ebt, EI_flap = Ebt³/12,
    /// EI_lag = Etb³/12, GJ = Gbt³/3, m′ = ρbt (textbook closed forms; 1e-12 relative).
    #[test]
    fn single_strip_matches_rectangle_formulas() {
        let (b, t) = (0.029, 30e-6);
        let p = SectionProperties::of(
            &[Strip {
                y_m: 0.0,
                z_m: 0.0,
                width_m: b,
                thickness_m: t,
                material: PET,
            }],
            None,
        );
        assert!(close(p.ea, 4e9 * b * t, 1e-12));
        assert!(close(p.ei_flap, 4e9 * b * t.powi(3) / 12.0, 1e-12));
        assert!(close(p.ei_lag, 4e9 * t * b.powi(3) / 12.0, 1e-12));
        assert!(close(p.gj, 1.45e9 * b * t.powi(3) / 3.0, 1e-12));
        assert!(close(p.mass_per_length, 1400.0 * b * t, 1e-12));
        assert_eq!((p.es_y, p.es_z, p.mass_centre_y), (0.0, 0.0, 0.0));
    }

    /// docs/physics.md §8's magnitudes: membrane 30 µm × 29 mm at 4 GPa gives EI_flap ≈ 2.6e-7 N·m²;
    /// one 1.0 × 0.2 mm carbon vein (70 GPa, G = 5 GPa) gives EI_flap ≈ 4.7e-5 N·m² about its own
    /// centroid and GJ ≈ 1.3e-5 N·m² (2 % for the two-digit figures quoted there), and 10 mm from
    /// the rod the vein's EI_lag is EA·y² = 1.4e4 N · 1e-4 m² = 1.4 N·m² (a hand check).
    #[test]
    fn physics_reference_magnitudes() {
        let membrane = SectionProperties::of(
            &[Strip {
                y_m: 0.0145,
                z_m: 0.0,
                width_m: 0.029,
                thickness_m: 30e-6,
                material: PET,
            }],
            None,
        );
        assert!(
            close(membrane.ei_flap, 2.61e-7, 0.02),
            "{}",
            membrane.ei_flap
        );
        let vein = |y: f64| Strip {
            y_m: y,
            z_m: 0.0,
            width_m: 1e-3,
            thickness_m: 0.2e-3,
            material: CARBON,
        };
        let own = SectionProperties::of(&[vein(0.0)], None);
        assert!(close(own.ei_flap, 4.7e-5, 0.02), "{}", own.ei_flap);
        assert!(close(own.gj, 1.33e-5, 0.02), "{}", own.gj);
        let off = SectionProperties::of(&[vein(0.010)], None);
        assert!(close(off.ei_lag, 1.4, 0.01), "{}", off.ei_lag);
    }

    /// Parallel axes: a part at (y, z) adds EA·y and EA·z to the first moments and EA·y², EA·z² to
    /// the second; the mass centre is the density-weighted centroid. Two equal strips at y = 5 and
    /// 15 mm put the tension and mass centres at 10 mm and the lag stiffness at
    /// EA(0.005² + 0.015²) + own terms (exact).
    #[test]
    fn offsets_follow_the_parallel_axis_theorem() {
        let strip = |y: f64| Strip {
            y_m: y,
            z_m: 1e-4,
            width_m: 2e-3,
            thickness_m: 1e-4,
            material: CARBON,
        };
        let p = SectionProperties::of(&[strip(0.005), strip(0.015)], None);
        let ea1 = 70e9 * 2e-7;
        assert!(close(p.es_y / p.ea, 0.010, 1e-12));
        assert!(close(p.es_z, 2.0 * ea1 * 1e-4, 1e-12));
        assert!(close(p.mass_centre_y, 0.010, 1e-12));
        let own = 70e9 * 1e-4 * 2e-3f64.powi(3) / 12.0;
        assert!(close(
            p.ei_lag,
            ea1 * (0.005f64.powi(2) + 0.015f64.powi(2)) + 2.0 * own,
            1e-12
        ));
        assert!(close(p.ei_coupling, ea1 * 1e-4 * 0.020, 1e-12));
    }

    /// The sleeve is a thin closed circle: Bredt's GJ = 4GA_enc²t/perimeter = 2πGr³t, I = πr³t, and
    /// its GJ exceeds that of the same wall slit open (G·2πr·t³/3) by 3(r/t)², the closed-section
    /// advantage (exact for thin walls).
    #[test]
    fn sleeve_is_a_closed_thin_tube() {
        let (r, t) = (0.5e-3, 30e-6);
        let s = Sleeve {
            radius_m: r,
            thickness_m: t,
            material: PET,
        };
        let p = SectionProperties::of(&[], Some(&s));
        let pi = std::f64::consts::PI;
        assert!(close(p.gj, 2.0 * pi * 1.45e9 * r.powi(3) * t, 1e-12));
        assert!(close(p.ei_flap, 4e9 * pi * r.powi(3) * t, 1e-12));
        assert!(close(p.mass_per_length, 1400.0 * 2.0 * pi * r * t, 1e-12));
        let open = 1.45e9 * (2.0 * pi * r) * t.powi(3) / 3.0;
        assert!(close(p.gj / open, 3.0 * (r / t).powi(2), 1e-12));
    }

    /// Trapeze terms of a strip centred on the reference line: ∫E r² = Etb³/12, ∫E r⁴ = Etb⁵/80,
    /// and twisting it with free ends (axial force zero, ε₁ = −κ²B/2EA) gives the classical
    /// cubic torque Etb⁵κ³/360 (the classical thin-strip result, Buckley 1914: with N = 0,
    /// M = κ³(D/2 − B²/2EA) = Etb⁵κ³(1/160 − 1/288)), exact. Hinged at one edge instead (u from 0 to b) the same strip has ∫E r⁴ = Etb⁵/5,
    /// 16× more.
    #[test]
    fn wagner_terms_give_the_thin_strip_cubic_torque() {
        let (b, t) = (0.03, 30e-6);
        let strip = |y: f64| Strip {
            y_m: y,
            z_m: 0.0,
            width_m: b,
            thickness_m: t,
            material: PET,
        };
        let e = 4e9;
        let p = SectionProperties::of(&[strip(0.0)], None);
        assert!(close(p.wagner.b, e * t * b.powi(3) / 12.0, 1e-12));
        assert!(close(p.wagner.d, e * t * b.powi(5) / 80.0, 1e-12));
        assert!(p.wagner.b_y.abs() < 1e-12 * e * t * b.powi(4));
        let cubic = 0.5 * p.wagner.d - p.wagner.b * p.wagner.b / (2.0 * p.ea);
        assert!(close(cubic, e * t * b.powi(5) / 360.0, 1e-12), "{cubic}");
        let hinged = SectionProperties::of(&[strip(0.5 * b)], None);
        assert!(close(hinged.wagner.d, e * t * b.powi(5) / 5.0, 1e-12));
        assert!(close(hinged.wagner.b_y, e * t * b.powi(4) / 4.0, 1e-12));
    }

    /// The 6×6 matrices carry the sums where the beam expects them: the mass matrix passes the
    /// model's own consistency checks (symmetric, m·I block, skew coupling giving the mass centre).
    #[test]
    fn section_matrices_are_consistent() {
        let strip = Strip {
            y_m: 0.01,
            z_m: 2e-4,
            width_m: 0.02,
            thickness_m: 1e-4,
            material: CARBON,
        };
        let p = SectionProperties::of(&[strip], None);
        let section = p.to_section(1e-4);
        let inertia = section.inertia_per_length("test").unwrap();
        assert!(close(inertia.mass, p.mass_per_length, 1e-12));
        assert!(close(
            inertia.first_moment.y,
            p.mass_per_length * 0.01,
            1e-12
        ));
        assert!(close(
            inertia.first_moment.z,
            p.mass_per_length * 2e-4,
            1e-12
        ));
        assert!(section.stiffness.cholesky().is_some());
    }
}
