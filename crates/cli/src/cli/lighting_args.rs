//! Lights, ambient, background, exposure and camera given on the command line instead of in the
//! scene file: the flags of every subcommand that renders a scene, gathered into the engine's
//! [`SceneOverrides`] (which a batch job's fields fill the same way). The rules are in
//! docs/lighting-options.md.

use super::named;
use illume::scene::overrides::{parse_rgb, parse_vec3, CameraOverride, LightSource, LightSpec, LookAt, SceneOverrides};

#[derive(clap::Args, Clone, Debug, Default)]
pub struct LightingArgs {
    /// Where the lights come from (default: the scene's, or the default rig when it has none)
    #[arg(long, value_parser = named::<LightSource>())]
    pub lights: Option<LightSource>,
    /// Add a light (repeatable), world space, angles in degrees:
    /// directional,dir=X,Y,Z[,intensity=I][,color=R,G,B] | point,pos=X,Y,Z[,intensity=I][,color=R,G,B][,range=R] |
    /// spot,pos=X,Y,Z,dir=X,Y,Z[,intensity=I][,color=R,G,B][,range=R][,inner=DEG][,outer=DEG]
    #[arg(long = "light", value_name = "KIND,KEY=VALUE,...", allow_hyphen_values = true)]
    pub light: Vec<LightSpec>,
    /// Ambient intensity I_a, linear R,G,B or one grey value (replaces the scene's and the rig's)
    #[arg(long, value_name = "R,G,B", value_parser = rgb, allow_hyphen_values = true)]
    pub ambient: Option<[f64; 3]>,
    /// Background colour, linear R,G,B or one grey value (replaces the scene's)
    #[arg(long, value_name = "R,G,B", value_parser = rgb, allow_hyphen_values = true)]
    pub background: Option<[f64; 3]>,
    /// Scale the image by 2^EV before it is encoded (PNG and EXR alike)
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f64,
    /// Camera position (the camera then looks at --camera-target, default the scene's centre)
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true)]
    pub camera_eye: Option<[f64; 3]>,
    /// The point the camera looks at
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true)]
    pub camera_target: Option<[f64; 3]>,
    /// The camera's up direction (default 0,1,0, glTF's up)
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true)]
    pub camera_up: Option<[f64; 3]>,
    /// Vertical field of view in degrees (makes the camera perspective)
    #[arg(long, value_name = "DEGREES")]
    pub yfov: Option<f64>,
    /// Camera at EYE looking at TARGET, each X,Y,Z: --camera-eye, --camera-target, --camera-up in one
    #[arg(long, value_name = "EYE:TARGET[:UP]", allow_hyphen_values = true,
          conflicts_with_all = ["camera_eye", "camera_target", "camera_up"])]
    pub look_at: Option<LookAt>,
}

fn vec3(s: &str) -> Result<[f64; 3], String> {
    parse_vec3(s).map(|v| v.to_array())
}

pub fn rgb(s: &str) -> Result<[f64; 3], String> {
    parse_rgb(s).map(|v| v.to_array())
}

impl LightingArgs {
    /// The overrides these flags ask for, checked.
    pub fn overrides(&self) -> anyhow::Result<SceneOverrides> {
        let overrides = SceneOverrides {
            lights: self.lights,
            extra_lights: self.light.clone(),
            ambient: self.ambient,
            background: self.background,
            exposure: self.exposure,
            camera: CameraOverride {
                eye: self.camera_eye,
                target: self.camera_target,
                up: self.camera_up,
                yfov: self.yfov,
                look_at: self.look_at,
            },
        };
        overrides.check()?;
        Ok(overrides)
    }
}

/// `overrides` applied to a loaded scene and its view; what the engine has to tell the user (the
/// default rig standing in for missing lights) goes to stderr, one line each.
pub fn apply(
    overrides: &SceneOverrides,
    scene: illume::Scene,
    view: illume::camera::View,
) -> anyhow::Result<(illume::Scene, illume::camera::View)> {
    let o = overrides.apply(scene, view)?;
    for notice in &o.notices {
        eprintln!("illume: {notice}");
    }
    Ok((o.scene, o.view))
}
