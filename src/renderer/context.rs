//! The long-lived part: instance, device, command pool and a cache of pipelines by variant.

use crate::error::Result;
use crate::gbuffer_layout::GBufferLayout;
use crate::gpu_types::SceneFeatures;
use crate::options::{ShadingMethod, SpecularModel};
use crate::passes;
use crate::vulkan::pipeline::Pipeline;
use crate::vulkan::{CommandPool, Device, DeviceSelector, Instance};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer; warnings and errors are collected (see
    /// [`Context::take_validation_messages`]). Also enabled by the env var ILLUME_VALIDATION=1.
    pub validation: bool,
    pub device: DeviceSelector,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub(crate) enum PipelineKey {
    GBuffer(GBufferLayout),
    /// Layout, specular model, scene features, how the lights are looped over, where materials are
    /// read, the workgroup size.
    Lighting(
        GBufferLayout,
        SpecularModel,
        SceneFeatures,
        passes::lighting::LightLoop,
        passes::lighting::MaterialFetch,
        (u32, u32),
    ),
    TileCulling(GBufferLayout, SceneFeatures),
    SurfaceLighting(ShadingMethod, SpecularModel, SceneFeatures),
    RasterColor(ShadingMethod, SpecularModel, SceneFeatures),
}

pub struct Context {
    // Field order is drop order: pipelines and the pool go before the device they belong to.
    pipelines: Mutex<HashMap<PipelineKey, Arc<Pipeline>>>,
    pub(crate) commands: CommandPool,
    pub device: Arc<Device>,
}

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let validation = options.validation || std::env::var("ILLUME_VALIDATION").is_ok_and(|v| v == "1");
        let instance = Arc::new(Instance::new(validation)?);
        let device = Device::new(instance, &options.device)?;
        let commands = CommandPool::new(&device)?;
        Ok(Context { pipelines: Mutex::new(HashMap::new()), commands, device })
    }

    /// Validation warnings and errors since the last call (always empty without validation).
    pub fn take_validation_messages(&self) -> Vec<String> {
        self.device.instance.validation.take()
    }

    /// The pipeline for `key`, created on first use and kept for the Context's lifetime.
    pub(crate) fn pipeline(&self, key: PipelineKey) -> Result<Arc<Pipeline>> {
        let mut cache = self.pipelines.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = cache.get(&key) {
            return Ok(p.clone());
        }
        let pipeline = Arc::new(match key {
            PipelineKey::GBuffer(layout) => passes::gbuffer::create_pipeline(&self.device, layout)?,
            PipelineKey::Lighting(layout, spec, features, lights, materials, workgroup) => {
                passes::lighting::create_pipeline(&self.device, layout, spec, features, lights, materials, workgroup)?
            }
            PipelineKey::TileCulling(layout, features) => passes::tile_culling::create_pipeline(&self.device, layout, features)?,
            PipelineKey::SurfaceLighting(method, spec, features) => {
                passes::surface_lighting::create_pipeline(&self.device, method, spec, features)?
            }
            PipelineKey::RasterColor(method, spec, features) => {
                passes::raster_color::create_pipeline(&self.device, method, spec, features)?
            }
        });
        cache.insert(key, pipeline.clone());
        Ok(pipeline)
    }
}
