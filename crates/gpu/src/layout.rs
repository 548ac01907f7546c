//! The structs the host uploads and the shaders read, each declared once:
//! `shader_struct!` makes the Rust struct (`repr(C)`, `bytemuck::Pod`) and
//! its WGSL declaration from the same fields in the same order, and the
//! shaders are composed with those declarations (`structs`), so the two
//! sides cannot drift apart by hand. Both live in storage buffers, whose
//! WGSL layout is C's for scalars, arrays of scalars and such structs; the
//! tests check it with the WGSL compiler's own layouter (naga), field by
//! field, for every struct here.

/// One struct both sides read: the Rust declaration, its WGSL name, and
/// what the layout test compares.
pub(crate) trait ShaderStruct {
    /// The struct's declaration in WGSL.
    const WGSL: &'static str;
    /// Its name in WGSL.
    #[cfg(test)]
    const NAME: &'static str;
    /// Each field's name and byte offset on the host.
    #[cfg(test)]
    fn offsets() -> Vec<(&'static str, usize)>;
}

/// Declares a struct the host uploads and a shader reads (see the module's
/// doc): `struct Host as Shader { field: type, ... }`, with types `u32`,
/// `f64`, arrays `[t; n]` of them, or another such struct.
macro_rules! shader_struct {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident as $wgsl:ident {
            $($(#[$fmeta:meta])* $fvis:vis $field:ident : $ty:tt),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $($(#[$fmeta])* $fvis $field: $ty),*
        }

        impl $crate::layout::ShaderStruct for $name {
            const WGSL: &'static str = concat!(
                "struct ", stringify!($wgsl), " {\n",
                $("    ", stringify!($field), ": ", $crate::layout::wgsl_type!($ty), ",\n",)*
                "}\n"
            );
            #[cfg(test)]
            const NAME: &'static str = stringify!($wgsl);
            #[cfg(test)]
            fn offsets() -> Vec<(&'static str, usize)> {
                vec![$((stringify!($field), std::mem::offset_of!($name, $field))),*]
            }
        }
    };
}

/// The WGSL type of a field's Rust type.
macro_rules! wgsl_type {
    (u32) => {
        "u32"
    };
    (f64) => {
        "f64"
    };
    ([$t:tt; $n:literal]) => {
        concat!(
            "array<",
            $crate::layout::wgsl_type!($t),
            ", ",
            stringify!($n),
            ">"
        )
    };
    ($other:ident) => {
        stringify!($other)
    };
}

pub(crate) use {shader_struct, wgsl_type};

/// Every struct the host shares with the shaders, declared in WGSL: what
/// `source` puts above every shader.
pub(crate) fn structs() -> String {
    [
        crate::cells::Grid::WGSL,
        crate::rates::Kernel::WGSL,
        crate::rates::Constants::WGSL,
        crate::step::Constants::WGSL,
        crate::hazard::Constants::WGSL,
        crate::entrainment::Constants::WGSL,
    ]
    .concat()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each struct's fields at the offsets and its size as naga lays the
    /// composed shader source out.
    fn laid_out_alike<T: ShaderStruct>(module: &naga::Module, layouter: &naga::proc::Layouter) {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(T::NAME))
            .unwrap_or_else(|| panic!("{} is not in the shaders", T::NAME));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{} is not a struct", T::NAME)
        };
        let device: Vec<(&str, usize)> = members
            .iter()
            .map(|m| (m.name.as_deref().unwrap_or(""), m.offset as usize))
            .collect();
        assert_eq!(device, T::offsets(), "{}'s fields", T::NAME);
        assert_eq!(
            *span as usize,
            std::mem::size_of::<T>(),
            "{}'s size",
            T::NAME
        );
        assert_eq!(layouter[handle].size, *span, "{}'s layout", T::NAME);
    }

    /// Every pass's source, composed as its pipeline is, parsed and
    /// validated by naga in 2D and 3D.
    fn modules() -> Vec<(String, naga::Module)> {
        let mut modules = Vec::new();
        for (name, pass) in crate::pass::ALL {
            for source in [crate::source::<2>(pass), crate::source::<3>(pass)] {
                let module = naga::front::wgsl::parse_str(&source)
                    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
                // Valid as the device will find it (f64 everywhere).
                let capabilities = naga::valid::Capabilities::FLOAT64;
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities)
                    .validate(&module)
                    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&source)));
                modules.push((name.to_string(), module));
            }
        }
        modules
    }

    #[test]
    fn every_pass_is_valid_wgsl() {
        assert_eq!(modules().len(), 10);
    }

    #[test]
    fn every_shared_struct_is_laid_out_as_on_the_host() {
        // Every pass's source holds every struct.
        for (_, module) in modules() {
            let mut layouter = naga::proc::Layouter::default();
            layouter.update(module.to_ctx()).unwrap();
            laid_out_alike::<crate::cells::Grid>(&module, &layouter);
            laid_out_alike::<crate::rates::Kernel>(&module, &layouter);
            laid_out_alike::<crate::rates::Constants>(&module, &layouter);
            laid_out_alike::<crate::step::Constants>(&module, &layouter);
            laid_out_alike::<crate::hazard::Constants>(&module, &layouter);
            laid_out_alike::<crate::entrainment::Constants>(&module, &layouter);
        }
    }

    shader_struct! {
        /// A host struct whose WGSL declaration a shader has changed by hand.
        struct Probe as Probe {
            a: u32,
            b: u32,
            c: f64,
        }
    }

    /// The check finds a field the shader's declaration has moved.
    #[test]
    #[should_panic(expected = "Probe's fields")]
    fn a_field_out_of_place_is_found() {
        assert_eq!(
            Probe::WGSL,
            "struct Probe {\n    a: u32,\n    b: u32,\n    c: f64,\n}\n"
        );
        let source = "struct Probe {\n    a: u32,\n    c: f64,\n    b: u32,\n}\n";
        let module = naga::front::wgsl::parse_str(source).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        laid_out_alike::<Probe>(&module, &layouter);
    }
}
