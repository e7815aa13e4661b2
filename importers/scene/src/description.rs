//! The description's types: options, camera, lights, materials, objects and their primitives.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::basis::Basis;

/// A complete scene: render options, one camera, lights, materials and objects.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDescription {
    /// How to render: resolution, sampling, dicing and output settings.
    pub options: Options,
    /// The camera the image is rendered through.
    pub camera: Camera,
    /// Light sources, in world space.
    pub lights: Vec<Light>,
    /// Materials; objects refer to them by index.
    pub materials: Vec<Material>,
    /// The geometry to render.
    pub objects: Vec<Object>,
}

/// Render options, named as RenderMan names them.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Image width and height in pixels.
    pub resolution: [u32; 2],
    /// Stratified samples per pixel in x and y (RenderMan's `PixelSamples`).
    pub pixel_samples: [u32; 2],
    /// Target micropolygon area in pixels (RenderMan's `ShadingRate`).
    pub shading_rate: f32,
    /// How much coarser blurred surfaces are diced and shaded (RenderMan's `motionfactor`): a
    /// surface that blurs `b` pixels over the shutter or through the lens is diced at a
    /// shading rate `1 + motion_factor · b / 16` times the scene's, since its detail is smeared
    /// over the blur anyway. 0 dices everything at the shading rate.
    pub motion_factor: f32,
    /// Most time intervals the hider cuts a moving grid's shutter into, to bound each
    /// micropolygon over each one (a power of two up to 32; 1 bounds it over the whole
    /// shutter). More give tighter bounds; the hider uses as many as keep a grid's motion to
    /// about 2 pixels per interval.
    pub time_intervals: u32,
    /// Bucket edge length in pixels.
    pub bucket_size: u32,
    /// Most micropolygons one grid may hold.
    pub max_grid_size: u32,
    /// How many times a primitive crossing the eye plane may be split before it is culled.
    pub eye_split_limit: u32,
    /// The reconstruction filter applied to the samples.
    pub pixel_filter: PixelFilter,
    /// Whether colour is interpolated across micropolygons or taken from one vertex.
    pub shading_interpolation: ShadingInterpolation,
    /// Linear radiance seen where no surface is (it lights nothing).
    pub background: [f32; 3],
    /// Seed of the sample pattern; the same seed gives the same image.
    pub seed: u32,
    /// Samples per shading point of each area (sphere, rect, disk) and dome light, stratified
    /// (Cycles' per-light samples of its branched path tracing).
    pub light_samples: u32,
    /// Accumulated opacity (every channel) at which a sample counts as opaque and what is
    /// behind it is pruned (RenderMan's `othreshold`, default 0.996; 1 keeps every point
    /// behind anything not wholly opaque).
    pub opacity_threshold: f32,
    /// Images to write when the render ends.
    pub outputs: Vec<Output>,
    /// Render only these pixels, `[x0, y0, x1, y1]` (x1, y1 exclusive), at the full frame's
    /// sample positions, so tiles of a frame are its pixels exactly (RenderMan's
    /// `CropWindow`, in pixels); `None`: the whole frame.
    pub crop_window: Option<[u32; 4]>,
}

impl Default for Options {
    /// RenderMan's defaults where it has them (shading rate 1, gaussian 2×2 filter, 16-pixel
    /// buckets, motion factor 1), with 4×4 pixel samples as film practice uses.
    fn default() -> Self {
        Options {
            resolution: [640, 480],
            pixel_samples: [4, 4],
            shading_rate: 1.0,
            motion_factor: 1.0,
            time_intervals: 32,
            bucket_size: 16,
            max_grid_size: 256,
            eye_split_limit: 10,
            pixel_filter: PixelFilter::default(),
            shading_interpolation: ShadingInterpolation::Smooth,
            background: [0.0; 3],
            seed: 0,
            light_samples: 16,
            opacity_threshold: 0.996,
            outputs: Vec::new(),
            crop_window: None,
        }
    }
}

/// A separable reconstruction filter and its total width in pixels (RenderMan's `PixelFilter`;
/// a width of 2 reaches one pixel either side of the pixel centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFilter {
    /// The filter's shape.
    pub kind: FilterKind,
    /// Total width in x and y, in pixels.
    pub width: [f32; 2],
}

impl Default for PixelFilter {
    /// RenderMan's default: gaussian, 2 pixels wide.
    fn default() -> Self {
        PixelFilter {
            kind: FilterKind::Gaussian,
            width: [2.0, 2.0],
        }
    }
}

/// The pixel filter shapes RenderMan and Cycles offer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterKind {
    /// Every sample inside the width weighs the same.
    Box,
    /// Weight falls linearly to zero at the edge of the width.
    Triangle,
    /// RenderMan's gaussian: exp(-2 (2x/width)²) per axis.
    Gaussian,
    /// The Catmull-Rom cubic (negative lobes, sharp).
    CatmullRom,
    /// Mitchell-Netravali with B = C = 1/3.
    Mitchell,
    /// Four-term Blackman-Harris window (Cycles' default shape).
    BlackmanHarris,
}

impl FilterKind {
    /// The width, in pixels, a filter gets when a file names only its shape: each shape's
    /// natural support (box 1, triangle 2, gaussian 2 as RenderMan, Catmull-Rom and Mitchell 4,
    /// Blackman-Harris 3). It exists so a bare filter name is well defined everywhere.
    pub fn default_width(self) -> f32 {
        match self {
            FilterKind::Box => 1.0,
            FilterKind::Triangle | FilterKind::Gaussian => 2.0,
            FilterKind::CatmullRom | FilterKind::Mitchell => 4.0,
            FilterKind::BlackmanHarris => 3.0,
        }
    }
}

impl PixelFilter {
    /// How many pixels of samples beyond a block of pixels the filter reaches, in x and y: what
    /// a bucket's sample region adds around its pixels.
    pub fn margin(&self) -> [u32; 2] {
        self.width.map(|w| (0.5 * w - 0.5).ceil().max(0.0) as u32)
    }
}

/// Colour interpolation across a micropolygon (RenderMan's `ShadingInterpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadingInterpolation {
    /// Colour interpolated from the micropolygon's vertices.
    Smooth,
    /// The colour of the micropolygon's first vertex.
    Constant,
}

/// One image written at the end of the render; the file extension picks the format.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Where to write: `.exr` (linear, with AOVs) or `.png` (sRGB-encoded RGBA).
    pub path: std::path::PathBuf,
    /// Extra channels for EXR output: `"Z"` (camera depth) and `"N"` (world-space normal).
    pub aovs: Vec<String>,
    /// Store EXR channels as 16-bit halves instead of 32-bit floats.
    pub half_float: bool,
    /// How a flat EXR's scanline blocks are compressed.
    pub compression: ExrCompression,
}

/// How a flat EXR's scanline blocks are compressed, by OpenEXR's names (what RenderMan's and
/// Nuke's EXR writers call their `compression` choice). Each is lossless.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExrCompression {
    /// Stored as they are (`none`): the fastest to write, the largest file.
    None,
    /// ZIP over one scanline a block (`zips`): any row reads alone.
    Zips,
    /// ZIP over 16 scanlines a block (`zip`): OpenEXR's, RenderMan's and Blender's usual
    /// choice, and the smallest of the three.
    #[default]
    Zip,
}

impl ExrCompression {
    /// Every choice, by its name.
    pub const ALL: [(&'static str, ExrCompression); 3] = [
        ("none", ExrCompression::None),
        ("zips", ExrCompression::Zips),
        ("zip", ExrCompression::Zip),
    ];

    /// The choice named `name` (OpenEXR's lower-case name), if it is one.
    pub fn named(name: &str) -> Option<ExrCompression> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|&(_, c)| c)
    }

    /// The names, for messages: `none, zips, zip`.
    pub fn names() -> String {
        Self::ALL.map(|(n, _)| n).join(", ")
    }
}

/// A value at one instant; lists of these are how everything that moves is described.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeSample<T> {
    /// Time in seconds (the shutter is given in the same units).
    pub time: f32,
    /// The value at that time.
    pub value: T,
}

/// A list of time samples sorted by time, at least one long.
pub type TimeSamples<T> = Vec<TimeSample<T>>;

/// A list of one sample at time 0: the way to say a value does not move.
pub fn static_samples<T>(value: T) -> TimeSamples<T> {
    vec![TimeSample { time: 0.0, value }]
}

/// Film height in millimetres that relates a vertical field of view to a focal length where a
/// file gives only one of them (a 35 mm still frame's 24 mm, as the reference cases assume).
pub const DEFAULT_FILM_HEIGHT_MM: f32 = 24.0;

/// The camera: projection, clipping, placement, lens and shutter.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// How the camera's view volume maps to the image.
    pub projection: Projection,
    /// Near clipping distance along the view axis (RenderMan's hither), in metres.
    pub near: f32,
    /// Far clipping distance along the view axis (RenderMan's yon), in metres.
    pub far: f32,
    /// Camera-to-world transform over time. The camera looks down its −Z axis with +Y up, as in
    /// glTF and USD.
    pub camera_to_world: TimeSamples<Mat4>,
    /// Lens f-stop; `None` is a pinhole (no depth of field).
    pub fstop: Option<f32>,
    /// Distance in metres to the plane in focus, along the view axis.
    pub focus_distance: Option<f32>,
    /// Lens focal length in millimetres, used with `fstop` for the aperture size.
    pub focal_length_mm: Option<f32>,
    /// Shutter open and close times in seconds; equal times mean no motion blur.
    pub shutter: [f32; 2],
}

/// A camera projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Perspective with the given vertical field of view.
    Perspective {
        /// Full vertical field of view in degrees.
        yfov_deg: f32,
    },
    /// Orthographic with the given half-height of the view volume in metres (glTF's `ymag`).
    Orthographic {
        /// Half the height of the view volume, in metres.
        ymag: f32,
    },
}

/// A light source. Units follow Blender (and Cycles' conversions of them) so the same scene is
/// equally bright in both. Every light has `shadows`: whether its light is blocked by the scene
/// (ray-traced shadows).
#[derive(Debug, Clone, PartialEq)]
pub enum Light {
    /// Light from a point, emitting `power_w` watts evenly: radiant intensity `power_w / 4π`
    /// W/sr. With `radius` > 0 it is a sphere of that radius (Blender's point radius, USD's
    /// SphereLight), of the same power and soft shadows.
    Point {
        /// Position in world space.
        position: Vec3,
        /// Emitted power in watts.
        power_w: f32,
        /// Linear RGB tint.
        color: Vec3,
        /// Radius of the emitting sphere in metres (0: a point).
        radius: f32,
        /// Whether the scene casts shadows from it.
        shadows: bool,
    },
    /// A point light masked by a cone, as Blender's spot light: zero beyond `outer_deg` and a
    /// smooth rise inside it over the `blend` of the cosine's range, as Cycles renders it
    /// (`smoothstep(0, 1, (cos θ − cos outer) / (blend · (1 − cos outer)))`).
    Spot {
        /// Position in world space.
        position: Vec3,
        /// Direction the cone points (normalised on use).
        direction: Vec3,
        /// Power in watts of the unmasked point light.
        power_w: f32,
        /// Half-angle in degrees where the light reaches zero.
        outer_deg: f32,
        /// Blender's spot_blend in [0, 1]: the fraction of `1 − cos outer` over which the mask
        /// rises from 0 at the cone's edge to 1 (0 is a hard cone).
        blend: f32,
        /// Linear RGB tint.
        color: Vec3,
        /// Radius of the emitting sphere in metres (0: a point).
        radius: f32,
        /// Whether the scene casts shadows from it.
        shadows: bool,
    },
    /// Parallel light, like the sun.
    Distant {
        /// Direction the light travels (normalised on use).
        direction: Vec3,
        /// Irradiance in W/m² on a surface facing the light.
        irradiance: f32,
        /// Linear RGB tint.
        color: Vec3,
        /// Whether the scene casts shadows from it.
        shadows: bool,
    },
    /// A rectangle of `width` × `height` in the XY plane of `transform`, centred at its origin,
    /// emitting `power_w` watts towards its −Z as Blender's square/rectangle area light: radiance
    /// `power_w / (π · area)`, a Lambertian emitter of that power, as Cycles renders it.
    Rect {
        /// Light-to-world transform.
        transform: Mat4,
        /// Extent along the light's X, in metres.
        width: f32,
        /// Extent along the light's Y, in metres.
        height: f32,
        /// Blender power in watts.
        power_w: f32,
        /// Linear RGB tint.
        color: Vec3,
        /// Whether the scene casts shadows from it.
        shadows: bool,
    },
    /// A disk of `radius` in the XY plane of `transform`, emitting towards its −Z as Blender's
    /// disk area light: radiance `power_w / (π · π radius²)`.
    Disk {
        /// Light-to-world transform.
        transform: Mat4,
        /// Radius in metres.
        radius: f32,
        /// Blender power in watts.
        power_w: f32,
        /// Linear RGB tint.
        color: Vec3,
        /// Whether the scene casts shadows from it.
        shadows: bool,
    },
    /// Light from every direction, as Blender's world background: radiance `color × strength`,
    /// times the lat-long `texture` when there is one.
    Dome {
        /// Linear RGB radiance before `strength`.
        color: Vec3,
        /// Multiplies `color` (Blender's background strength).
        strength: f32,
        /// A lat-long (equirectangular) image, as an absolute path.
        texture: Option<std::path::PathBuf>,
        /// Rotation of the dome: dome-to-world.
        transform: Mat4,
        /// Whether the scene occludes it (ambient occlusion).
        shadows: bool,
    },
}

/// Blender's spot_blend for a cone whose light is full within the half-angle `inner_deg` and
/// zero beyond `outer_deg`, as Blender's glTF importer converts KHR_lights_punctual's cone
/// angles: `1 − inner / outer`, clamped to [0, 1]. Cycles' smoothstep runs on the cosine, so
/// full strength starts somewhat inside `inner_deg`, not at it.
pub fn spot_blend_from_cone(inner_deg: f32, outer_deg: f32) -> f32 {
    if outer_deg > 0.0 {
        (1.0 - inner_deg / outer_deg).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// A material: how a surface scatters light.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The name objects use to refer to it.
    pub name: String,
    /// The scattering model and its parameters.
    pub model: MaterialModel,
    /// Linear opacity per channel, carried to the hider (1 is opaque).
    pub opacity: Vec3,
    /// Texture maps multiplying the model's factors, as glTF's do.
    pub textures: MaterialTextures,
    /// Whether back faces are rendered (true) or culled (false), as glTF's `doubleSided`.
    pub double_sided: bool,
    /// How opacity is used (glTF's `alphaMode`).
    pub alpha_mode: AlphaMode,
    /// Under [`AlphaMode::Mask`], surfaces whose opacity is below this are not there.
    pub alpha_cutoff: f32,
    /// Displacement along the normal, run on every grid before shading.
    pub displacement: Option<DisplacementDesc>,
}

/// Scalar displacement along the surface normal: the surface moves by
/// `offset + scale × (texture value, or amount)`, in object-space units.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplacementDesc {
    /// The constant value displaced by when there is no texture.
    pub amount: f32,
    /// A scalar texture (channel default R, linear by default) giving the value instead.
    pub texture: Option<TextureRef>,
    /// Multiplies the value.
    pub scale: f32,
    /// Added to the scaled value.
    pub offset: f32,
    /// The most the surface moves, object-space units (primitive bounds grow by it).
    pub bound: f32,
}

impl Material {
    /// Every texture the material reads (its maps and its displacement's), for passes that
    /// rewrite where images come from.
    pub fn textures_mut(&mut self) -> impl Iterator<Item = &mut TextureRef> {
        let t = &mut self.textures;
        let displacement = self.displacement.as_mut().map(|d| &mut d.texture);
        [
            &mut t.base_color,
            &mut t.metallic_roughness,
            &mut t.metallic,
            &mut t.roughness,
            &mut t.normal,
            &mut t.occlusion,
            &mut t.emissive,
            &mut t.opacity,
            &mut t.specular,
        ]
        .into_iter()
        .chain(displacement)
        .filter_map(Option::as_mut)
    }

    /// A material with `model` and the defaults of every other field: opaque, double-sided,
    /// untextured.
    pub fn new(name: impl Into<String>, model: MaterialModel) -> Material {
        Material {
            name: name.into(),
            model,
            opacity: Vec3::ONE,
            textures: MaterialTextures::default(),
            double_sided: true,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            displacement: None,
        }
    }

    /// The material objects get when they name none: Blender's default surface (the
    /// metallic-roughness model with base colour 0.8, metallic 0, roughness 0.5).
    pub fn default_surface() -> Material {
        Material::new(
            "default",
            MaterialModel::MetallicRoughness {
                base_color: Vec3::splat(0.8),
                metallic: 0.0,
                roughness: 0.5,
                emissive: Vec3::ZERO,
            },
        )
    }
}

/// glTF's `alphaMode`: what opacity does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AlphaMode {
    /// Opacity is ignored: the surface is opaque.
    #[default]
    Opaque,
    /// The surface is there where opacity reaches the cutoff and absent elsewhere.
    Mask,
    /// Opacity blends the surface over what is behind it (carried to the hider).
    Blend,
}

/// The texture maps of a material, each optional. Factors of the model multiply them, as in
/// glTF; `matte` and `plastic` use `base_color` as their `color_texture`.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialTextures {
    /// Base (diffuse) colour, RGB; its alpha multiplies opacity.
    pub base_color: Option<TextureRef>,
    /// glTF's packed map: G roughness, B metallic.
    pub metallic_roughness: Option<TextureRef>,
    /// Metallic alone (scalar, channel default B).
    pub metallic: Option<TextureRef>,
    /// Roughness alone (scalar, channel default G).
    pub roughness: Option<TextureRef>,
    /// Tangent-space normal map.
    pub normal: Option<TextureRef>,
    /// Scale of the normal map's X and Y (glTF's `normalTexture.scale`).
    pub normal_scale: f32,
    /// Ambient occlusion (R), which darkens the light a surface receives.
    pub occlusion: Option<TextureRef>,
    /// How much of the occlusion map applies (glTF's `occlusionTexture.strength`).
    pub occlusion_strength: f32,
    /// Emitted colour, RGB, times the model's emissive factor.
    pub emissive: Option<TextureRef>,
    /// Opacity (scalar, channel default R), times the material's opacity.
    pub opacity: Option<TextureRef>,
    /// Specular colour, RGB, times `plastic`'s `specular_color` (OBJ's `map_Ks`).
    pub specular: Option<TextureRef>,
}

impl Default for MaterialTextures {
    /// No textures; normal scale and occlusion strength 1 (glTF's defaults).
    fn default() -> Self {
        MaterialTextures {
            base_color: None,
            metallic_roughness: None,
            metallic: None,
            roughness: None,
            normal: None,
            normal_scale: 1.0,
            occlusion: None,
            occlusion_strength: 1.0,
            emissive: None,
            opacity: None,
            specular: None,
        }
    }
}

impl MaterialTextures {
    /// Every texture present, with the name of its slot.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &TextureRef)> {
        [
            ("base_color", &self.base_color),
            ("metallic_roughness", &self.metallic_roughness),
            ("metallic", &self.metallic),
            ("roughness", &self.roughness),
            ("normal", &self.normal),
            ("occlusion", &self.occlusion),
            ("emissive", &self.emissive),
            ("opacity", &self.opacity),
            ("specular", &self.specular),
        ]
        .into_iter()
        .filter_map(|(name, t)| t.as_ref().map(|t| (name, t)))
    }
}

/// Where a texture's image comes from. Images are decoded by the renderer, once per frame.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageSource {
    /// A PNG, JPEG or EXR file.
    File(PathBuf),
    /// Encoded image bytes held in the asset (a glTF data: URI or a .glb buffer view).
    Embedded {
        /// A name for messages (the glTF image's name or `images[i]`).
        name: String,
        /// The encoded file (PNG or JPEG).
        bytes: Arc<[u8]>,
    },
}

impl std::fmt::Display for ImageSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ImageSource::File(p) => write!(f, "{}", p.display()),
            ImageSource::Embedded { name, .. } => write!(f, "{name} (embedded)"),
        }
    }
}

/// What a lookup outside [0, 1] reads (glTF's sampler wrap modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wrap {
    /// The image tiles.
    #[default]
    Repeat,
    /// The edge texels extend.
    Clamp,
    /// The image tiles, every other copy mirrored.
    Mirror,
}

/// One channel of an image, for scalar slots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Red.
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// Alpha.
    A,
}

/// How an image's values are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorSpace {
    /// sRGB-encoded (decoded to linear on load); colour images usually are.
    Srgb,
    /// Linear values (data maps, EXR).
    Linear,
}

/// A texture map in a material slot: its image, which texture coordinates it reads and how.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureRef {
    /// The image.
    pub image: ImageSource,
    /// Which texture coordinate set (0: `st`, 1: glTF's `TEXCOORD_1`).
    pub uv_set: u32,
    /// Wrap modes along s and t.
    pub wrap: [Wrap; 2],
    /// KHR_texture_transform: lookup = offset + R(rotation) · (scale ⊙ st), glTF's order.
    pub offset: Vec2,
    /// KHR_texture_transform rotation in radians (counter-clockwise in the image).
    pub rotation: f32,
    /// KHR_texture_transform scale.
    pub scale: Vec2,
    /// For scalar slots: which channel; `None` is the slot's default.
    pub channel: Option<Channel>,
    /// How the image is encoded; `None` is the slot's default (sRGB for colour slots).
    pub color_space: Option<ColorSpace>,
}

impl TextureRef {
    /// A texture reading `image` with texture coordinate set 0, repeating, untransformed.
    pub fn new(image: ImageSource) -> TextureRef {
        TextureRef {
            image,
            uv_set: 0,
            wrap: [Wrap::Repeat; 2],
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
            channel: None,
            color_space: None,
        }
    }
}

/// The closed set of scattering models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialModel {
    /// Emits its colour, unlit (RenderMan's `constant`).
    Constant {
        /// Outgoing radiance.
        color: Vec3,
    },
    /// Lambertian diffuse (RenderMan's `matte`).
    Matte {
        /// Diffuse albedo.
        color: Vec3,
    },
    /// RenderMan's `plastic`: diffuse plus a glossy highlight.
    Plastic {
        /// Diffuse colour.
        color: Vec3,
        /// Highlight colour.
        specular_color: Vec3,
        /// Diffuse weight.
        kd: f32,
        /// Specular weight.
        ks: f32,
        /// Highlight roughness (RenderMan's, 0.1 by default).
        roughness: f32,
    },
    /// glTF 2.0's metallic-roughness model.
    MetallicRoughness {
        /// Base colour (albedo for dielectrics, F0 for metals).
        base_color: Vec3,
        /// 0 for dielectrics, 1 for metals.
        metallic: f32,
        /// Perceptual roughness, squared to get GGX alpha.
        roughness: f32,
        /// Emitted radiance.
        emissive: Vec3,
    },
}

/// A piece of geometry placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Name for messages and statistics.
    pub name: String,
    /// Index into [`SceneDescription::materials`]; `None` uses [`Material::default_surface`].
    pub material: Option<usize>,
    /// Object-to-world transform over time.
    pub object_to_world: TimeSamples<Mat4>,
    /// The surface itself, in object space.
    pub primitive: Primitive,
    /// The primitive's points over time, for a shape that deforms (a skin, morph targets,
    /// simulated or cached points); empty for a rigid one. Each sample replaces the
    /// primitive's points (and a polygon mesh's normals) at its time, with the same topology;
    /// [`crate::deformation::check`] says what a valid list is.
    pub deformation: TimeSamples<Deformation>,
}

/// A deforming shape's points (and normals) at one time: what replaces the primitive's own at
/// that time. It exists so one topology can carry a shape per motion key.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformation {
    /// One point per point of the primitive, in object space.
    pub points: Vec<Vec3>,
    /// One normal per point (polygon meshes only); `None` keeps the mesh's own normals.
    pub normals: Option<Vec<Vec3>>,
}

/// The closed set of primitive descriptions. Geometry is in object space.
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// Independent bicubic patches, 16 control points each, u varying fastest.
    BicubicPatches {
        /// Basis along u.
        u_basis: Basis,
        /// Basis along v.
        v_basis: Basis,
        /// 16 × patch-count control points.
        points: Vec<Vec3>,
    },
    /// RenderMan's bicubic `PatchMesh`: a `nu` × `nv` control net, u varying fastest, which the
    /// bases' steps cut into patches; a wrapped direction is periodic.
    BicubicPatchMesh {
        /// Basis along u.
        u_basis: Basis,
        /// Basis along v.
        v_basis: Basis,
        /// Control points along u.
        nu: usize,
        /// Control points along v.
        nv: usize,
        /// Whether the mesh is periodic in u.
        u_wrap: bool,
        /// Whether the mesh is periodic in v.
        v_wrap: bool,
        /// `nu × nv` control points.
        points: Vec<Vec3>,
    },
    /// Independent bilinear patches, 4 corners each in RenderMan's order: (u,v) = (0,0), (1,0),
    /// (0,1), (1,1).
    BilinearPatches {
        /// 4 × patch-count corner points.
        points: Vec<Vec3>,
    },
    /// Polygons sharing vertices (USD's and OBJ's face-vertex layout).
    PolygonMesh {
        /// Vertex positions.
        points: Vec<Vec3>,
        /// Number of vertices of each face (3 or more).
        face_vertex_counts: Vec<u32>,
        /// Vertex indices, face after face.
        face_vertex_indices: Vec<u32>,
        /// Optional per-vertex normals (one per point).
        normals: Option<Vec<Vec3>>,
        /// Optional texture coordinates: one per point, or one per face-vertex (face-varying)
        /// when `st_indices` is absent and the length says so, or indexed by `st_indices`. They
        /// follow glTF's convention: t = 0 is the top row of an image.
        st: Option<Vec<[f32; 2]>>,
        /// Optional indices into `st`, one per face-vertex.
        st_indices: Option<Vec<u32>>,
        /// Optional second texture coordinate set (glTF's `TEXCOORD_1`), one per point.
        st1: Option<Vec<[f32; 2]>>,
        /// Optional vertex colours (linear RGB and alpha, one per point; alpha 1 where the file
        /// gives RGB): RGB multiplies the base colour, alpha the opacity of a blended or masked
        /// material (glTF's `COLOR_0`).
        colors: Option<Vec<Vec4>>,
    },
    /// A Catmull-Clark subdivision surface: the limit surface of the cage is rendered.
    SubdivisionMesh(SubdivisionMesh),
}

/// A Catmull-Clark control cage with its tags (USD's `Mesh` with `subdivisionScheme =
/// "catmullClark"`, OpenSubdiv's topology descriptor).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SubdivisionMesh {
    /// Cage vertex positions.
    pub points: Vec<Vec3>,
    /// Number of vertices of each face (3 or more).
    pub face_vertex_counts: Vec<u32>,
    /// Vertex indices, face after face.
    pub face_vertex_indices: Vec<u32>,
    /// Sharp edges: the two vertex indices and the sharpness (0 smooth, 10 or more infinitely
    /// sharp; semi-sharp values in between).
    pub creases: Vec<([u32; 2], f32)>,
    /// Sharp vertices: vertex index and sharpness.
    pub corners: Vec<(u32, f32)>,
    /// Indices of faces that are holes (not rendered; they still shape their neighbours).
    pub holes: Vec<u32>,
    /// How boundary edges and corners are interpolated.
    pub interpolate_boundary: InterpolateBoundary,
    /// How the texture coordinates are interpolated.
    pub face_varying_interpolation: FaceVaryingInterpolation,
    /// Optional texture coordinates: one per point, one per face-vertex, or indexed by
    /// `st_indices`.
    pub st: Option<Vec<[f32; 2]>>,
    /// Optional index into `st` per face-vertex (face-varying texture coordinates).
    pub st_indices: Option<Vec<u32>>,
    /// Optional vertex colours (linear RGB and alpha, as a polygon mesh's) laid out as `st`
    /// is: one per point, one per face-vertex, or indexed by `color_indices` (USD's vertex,
    /// faceVarying and, one value per face, uniform `displayColor`). OpenSubdiv interpolates
    /// them as a face-varying channel, by `face_varying_interpolation`.
    pub colors: Option<Vec<Vec4>>,
    /// Optional index into `colors` per face-vertex.
    pub color_indices: Option<Vec<u32>>,
}

/// Boundary interpolation of a subdivision mesh (USD's `interpolateBoundary`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InterpolateBoundary {
    /// Faces on the boundary are not rendered.
    None,
    /// Boundary edges are sharp; corners smooth.
    EdgeOnly,
    /// Boundary edges and corners are sharp (USD's default).
    #[default]
    EdgeAndCorner,
}

/// Face-varying interpolation of a subdivision mesh's texture coordinates (USD's
/// `faceVaryingLinearInterpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FaceVaryingInterpolation {
    /// Smooth everywhere.
    None,
    /// Linear at corners.
    CornersOnly,
    /// Linear at corners and where three or more regions meet (USD's default).
    #[default]
    CornersPlus1,
    /// As `CornersPlus1`, and more.
    CornersPlus2,
    /// Linear along boundaries.
    Boundaries,
    /// Linear everywhere.
    All,
}

impl Primitive {
    /// The primitive's points (control points or vertices), in object space: what a
    /// [`Deformation`] replaces, and what bounds are estimated from. Every supported surface
    /// lies inside the convex hull of its control points except Hermite and power-basis
    /// patches, whose "points" are coefficients; for those a bound is only an estimate.
    pub fn points(&self) -> &[Vec3] {
        match self {
            Primitive::BicubicPatches { points, .. }
            | Primitive::BicubicPatchMesh { points, .. }
            | Primitive::BilinearPatches { points }
            | Primitive::PolygonMesh { points, .. } => points,
            Primitive::SubdivisionMesh(m) => &m.points,
        }
    }

    /// A short name of the primitive type, for statistics and `reyes info`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Primitive::BicubicPatches { .. } => "bicubic patches",
            Primitive::BicubicPatchMesh { .. } => "bicubic patch mesh",
            Primitive::BilinearPatches { .. } => "bilinear patches",
            Primitive::PolygonMesh { .. } => "polygon mesh",
            Primitive::SubdivisionMesh(_) => "subdivision mesh",
        }
    }
}
