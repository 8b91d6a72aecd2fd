//! From jobs to images: a job whose camera is `"all"` or an orbit is one line in, many images out.
//! Each image gets its output path from the job's template and a global index (its place in the
//! expanded list), which is what shards split.

use super::manifest::{Cameras, Job};
use super::shard::Shard;
use crate::aov::{Aov, FileFormat};
use crate::error::{Error, Result, Shortage};
use crate::options::Named;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The camera one image is rendered through.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraPick {
    /// The scene's first camera, else one framing the scene.
    Default,
    Index(usize),
    Name(String),
    Pose {
        eye: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        yfov: f64,
    },
    /// Camera `k` of `count` on an orbit around the scene's bounds.
    Orbit {
        k: u32,
        count: u32,
        elevation: f64,
    },
    /// Pose `k` of a job's seeded random poses.
    Random {
        k: u32,
        poses: crate::camera::RandomPoses,
    },
}

/// One image to render.
#[derive(Clone, Debug)]
pub struct Image {
    /// Its place in the expanded list of the whole manifest (what `--shard` splits).
    pub index: usize,
    /// The job it comes from (an index into the jobs).
    pub job: usize,
    pub camera: CameraPick,
    /// What `{camera}` became in the output path.
    pub camera_label: String,
    /// When it is drawn (None: the rest pose), and its frame number in the job's `frames`.
    pub time: Option<f64>,
    pub frame: Option<usize>,
    pub output: PathBuf,
    /// The EXR files its AOVs go to (none when the job asks for none).
    pub aov_files: Vec<AovFile>,
    /// Where its camera goes as JSON (`camera-json`: the output's path with `.json`).
    pub camera_json: Option<PathBuf>,
}

/// One EXR file of AOV layers.
#[derive(Clone, Debug, PartialEq)]
pub struct AovFile {
    pub path: PathBuf,
    pub aovs: Vec<Aov>,
    /// The file is the image's output: the lit image is its first layer.
    pub beauty: bool,
    pub format: crate::aov::FileFormat,
}

impl Image {
    /// Every file this image writes: its output, its AOV files and its camera JSON.
    pub fn files(&self) -> impl Iterator<Item = &Path> {
        std::iter::once(self.output.as_path())
            .chain(self.aov_files.iter().map(|f| f.path.as_path()).filter(|p| *p != self.output))
            .chain(self.camera_json.as_deref())
    }

    /// Every file this image writes, each under the name a reader looks it up by: `color` (the
    /// output), `beauty` (the AOV EXR whose first layer is the lit image, when there is one), each
    /// AOV's name (its EXR; layers of one file each name that file), `depth_png16`, `depth_npy`,
    /// `camera_json`. One name per file and the order of [`Image::files`]' files, so a new kind of
    /// file is named here.
    pub fn named_files(&self) -> Vec<(String, &Path)> {
        let mut named = vec![("color".to_string(), self.output.as_path())];
        for file in &self.aov_files {
            let path = file.path.as_path();
            match file.format {
                FileFormat::DepthPng16 { .. } => named.push(("depth_png16".into(), path)),
                FileFormat::DepthNpy => named.push(("depth_npy".into(), path)),
                FileFormat::Exr => {
                    if file.beauty {
                        named.push(("beauty".into(), path));
                    }
                    named.extend(file.aovs.iter().map(|a| (a.name().to_string(), path)));
                }
            }
        }
        named.extend(self.camera_json.as_deref().map(|p| ("camera_json".to_string(), p)));
        named
    }

    /// Whether the output itself is written as an EXR of the lit image and AOV layers.
    pub fn output_has_aovs(&self) -> bool {
        self.aov_files.iter().any(|f| f.beauty)
    }
}

/// The most images a batch expands into unless the caller allows more: a million images hold about
/// 300 MB of paths and cameras before the first renders (measured; docs/batch.md), and take most
/// of a day at the tens of images a second a CPU renders small frames at. Counted before any image
/// is made, so that a count of 10⁹ is an error, not an allocation.
pub const DEFAULT_MAX_IMAGES: usize = 1_000_000;

/// How a manifest is expanded.
#[derive(Clone, Copy, Debug)]
pub struct ExpandOptions {
    /// The most images the whole manifest may expand into (every shard's together).
    pub max_images: usize,
    /// The images made: only this shard's (the others' outputs are still compared with them).
    pub shard: Shard,
    /// The host memory, in bytes, the expansion may take (None: what the allocator gives).
    pub host_memory: Option<u64>,
}

impl Default for ExpandOptions {
    fn default() -> Self {
        ExpandOptions { max_images: DEFAULT_MAX_IMAGES, shard: Shard::WHOLE, host_memory: None }
    }
}

/// A manifest expanded: the shard's images, and how many the whole manifest has.
#[derive(Clone, Debug)]
pub struct Expansion {
    /// The shard's images, in index order.
    pub images: Vec<Image>,
    /// Every shard's images together.
    pub total: usize,
    /// Every shard's files, for [`Expansion::writes`].
    seen: Seen,
}

impl Expansion {
    /// The manifest line of the job whose image (of any shard) writes `path`, if one does: a file
    /// the run's other outputs (its trace) must not replace.
    pub fn writes(&self, path: &Path) -> Option<usize> {
        self.seen.get(path)
    }
}

/// Expands `jobs` into images, every shard's. `camera_count` gives a scene's number of cameras (for
/// `"all"`; it is asked once per scene).
pub fn expand(jobs: &[Job], camera_count: impl FnMut(&Path) -> Result<usize>) -> Result<Vec<Image>> {
    Ok(expand_with(jobs, camera_count, &ExpandOptions::default())?.images)
}

/// Expands `jobs` into the images of `options.shard`: the images are counted first (an error
/// naming the job at which the count passes `options.max_images`), then every image's files are
/// compared with every other's, and only the shard's images are made.
pub fn expand_with(
    jobs: &[Job],
    mut camera_count: impl FnMut(&Path) -> Result<usize>,
    options: &ExpandOptions,
) -> Result<Expansion> {
    let mut counts: HashMap<PathBuf, usize> = HashMap::new();
    // Each job's number of cameras, then the whole count, before any image is made.
    let mut cameras = Vec::with_capacity(jobs.len());
    let mut total: u128 = 0;
    for job in jobs {
        let n = match &job.cameras {
            Cameras::Default | Cameras::Index(_) | Cameras::Name(_) | Cameras::Pose { .. } => 1,
            Cameras::Orbit(o) => o.count as usize,
            Cameras::Random(r) => r.count as usize,
            Cameras::All => {
                let n = match counts.get(&job.scene) {
                    Some(&n) => n,
                    None => {
                        let n = camera_count(&job.scene)?;
                        counts.insert(job.scene.clone(), n);
                        n
                    }
                };
                if n == 0 {
                    return Err(Error::Options(format!(
                        "line {}: `camera` \"all\": {} has no cameras",
                        job.line,
                        job.scene.display()
                    )));
                }
                n
            }
        };
        let images = (n as u128).checked_mul(job.times.count() as u128);
        total = images.and_then(|i| total.checked_add(i)).unwrap_or(u128::MAX);
        if total > options.max_images as u128 {
            let count =
                |n: Option<u128>| n.filter(|&n| n != u128::MAX).map_or_else(|| "uncountably many".into(), |n| n.to_string());
            return Err(Error::Options(format!(
                "line {}: the batch reaches {} images at this job ({} of its own), more than the limit of {}",
                job.line,
                count(Some(total)),
                count(images),
                options.max_images
            )));
        }
        cameras.push(n);
    }
    // Room made once, for the shard's images and every image's output (an image usually writes
    // nothing else); a cap raised beyond the memory there is is an error, not an abort.
    let total = total as usize;
    let mut images = Vec::new();
    let mine = total.div_ceil(options.shard.count as usize);
    let mut seen = Seen::default();
    // An image's own paths and labels come to about as much again as its struct.
    let need = (mine as u64 * 2 * std::mem::size_of::<Image>() as u64).saturating_add(total as u64 * 50);
    let what = || format!("expanding the batch's {total} images");
    if let Some(budget) = options.host_memory.filter(|&b| need > b) {
        return Err(Error::OutOfMemory { what: what(), bytes: need, heap: None, shortage: Shortage::HostBudget(budget) });
    }
    if images.try_reserve_exact(mine).is_err() || seen.files.try_reserve(total).is_err() {
        return Err(Error::OutOfMemory { what: what(), bytes: need, heap: None, shortage: Shortage::HostAllocation });
    }
    let mut index = 0;
    for (j, (job, &picks)) in jobs.iter().zip(&cameras).enumerate() {
        let frames = job.times.count();
        let template = job.output.to_string_lossy().into_owned();
        for (many, placeholder, count) in [(picks > 1, "{camera}", picks), (frames > 1, "{frame}", frames)] {
            if many && !template.contains(placeholder) {
                return Err(Error::Options(format!(
                    "line {}: `output` {template} names one file for {count} images: put {placeholder} in it",
                    job.line
                )));
            }
        }
        let digits = frames.to_string().len();
        for p in 0..picks {
            let (camera, label) = pick(job, p, picks);
            for f in 0..frames {
                let (time, frame) = job.times.at(f);
                let frame_label = frame.map(|k| format!("{k:0digits$}"));
                let filled =
                    |t: &str| fill(&t.replace("{frame}", frame_label.as_deref().unwrap_or("0")), &job.scene, &label, job.line);
                let output = PathBuf::from(filled(&template)?);
                let aov_files = aov_files(job, &output, &|t: &str| filled(t))?;
                let camera_json = job.camera_json.then(|| output.with_extension("json"));
                let image = Image {
                    index,
                    job: j,
                    camera: camera.clone(),
                    camera_label: label.clone(),
                    time,
                    frame,
                    output,
                    aov_files,
                    camera_json,
                };
                for path in image.files() {
                    if let Some(other) = seen.insert(path, job.line) {
                        return Err(Error::Options(format!(
                            "line {}: output {} is also line {other}'s",
                            job.line,
                            path.display()
                        )));
                    }
                }
                if options.shard.takes(index) {
                    images.push(image);
                }
                index += 1;
            }
        }
    }
    Ok(Expansion { images, total: index, seen })
}

/// Camera `p` of a job's `count`, and what `{camera}` becomes for it.
fn pick(job: &Job, p: usize, count: usize) -> (CameraPick, String) {
    match &job.cameras {
        Cameras::Default => (CameraPick::Default, "default".into()),
        Cameras::Index(i) => (CameraPick::Index(*i), i.to_string()),
        Cameras::Name(n) => (CameraPick::Name(n.clone()), file_safe(n)),
        Cameras::Pose { eye, target, up, yfov } => {
            (CameraPick::Pose { eye: *eye, target: *target, up: *up, yfov: *yfov }, "pose".into())
        }
        Cameras::All => (CameraPick::Index(p), p.to_string()),
        Cameras::Orbit(o) => {
            let digits = count.to_string().len();
            (CameraPick::Orbit { k: p as u32, count: o.count, elevation: o.elevation }, format!("{p:0digits$}"))
        }
        Cameras::Random(r) => {
            let digits = count.to_string().len();
            (CameraPick::Random { k: p as u32, poses: *r }, format!("{p:0digits$}"))
        }
    }
}

/// The files the images so far write, as the files they name ([`resolved`]), each with its job's
/// line. Kept as 128-bit hashes (two independent keys), so that comparing a million images' files
/// costs tens of megabytes, not their paths.
#[derive(Clone, Debug, Default)]
struct Seen {
    files: HashMap<[u64; 2], usize>,
    keys: (std::hash::RandomState, std::hash::RandomState),
    /// The last folder resolved and what it resolved to: a job's images share folders.
    folder: Option<(PathBuf, Option<PathBuf>)>,
}

impl Seen {
    /// The line that writes `path`, if one does.
    fn get(&self, path: &Path) -> Option<usize> {
        use std::hash::BuildHasher;
        let file = resolved(path, &mut None);
        self.files.get(&[self.keys.0.hash_one(&file), self.keys.1.hash_one(&file)]).copied()
    }

    /// Records `path` for `line`; the line that wrote it before, if one did.
    fn insert(&mut self, path: &Path, line: usize) -> Option<usize> {
        use std::hash::BuildHasher;
        let file = resolved(path, &mut self.folder);
        self.files.insert([self.keys.0.hash_one(&file), self.keys.1.hash_one(&file)], line)
    }
}

/// The file an output path names, for telling outputs apart: its folder with links resolved where
/// it exists, else with `.` and `..` taken out as written, then its name. So `o/s.png`,
/// `o/x/../s.png` and the same name through a linked folder are one output.
/// `folder` caches the last folder canonicalised.
fn resolved(path: &Path, folder: &mut Option<(PathBuf, Option<PathBuf>)>) -> PathBuf {
    use std::path::Component;
    let lexical = |p: &Path| {
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                    out.pop();
                }
                c => out.push(c),
            }
        }
        out
    };
    let (Some(parent), Some(name)) = (path.parent(), path.file_name()) else { return lexical(path) };
    let parent = if parent.as_os_str().is_empty() { Path::new(".") } else { parent };
    let canonical = match folder {
        Some((p, c)) if p == parent => c.clone(),
        _ => {
            let c = std::fs::canonicalize(parent).ok();
            *folder = Some((parent.to_path_buf(), c.clone()));
            c
        }
    };
    match canonical {
        Some(folder) => folder.join(name),
        None => lexical(path),
    }
}

/// Where an image's AOVs go: the job's `aov-output` template (one file per AOV when it has
/// `{aov}`), else the output itself when it is an EXR, else the output's path with `.aov.exr`.
fn aov_files(job: &Job, output: &Path, fill: &dyn Fn(&str) -> Result<String>) -> Result<Vec<AovFile>> {
    if job.aovs.is_empty() {
        return Ok(Vec::new());
    }
    let Some(template) = &job.aov_output else {
        let beauty = output.extension().is_some_and(|e| e == "exr");
        let path = if beauty { output.to_path_buf() } else { output.with_extension("aov.exr") };
        return Ok(depth_files(job, output)
            .chain([AovFile { path, aovs: job.aovs.clone(), beauty, format: FileFormat::Exr }])
            .collect());
    };
    let template = template.to_string_lossy();
    let file = |t: &str, aovs: Vec<Aov>| -> Result<AovFile> {
        let path = PathBuf::from(fill(t)?);
        Ok(AovFile { beauty: path == output, path, aovs, format: FileFormat::Exr })
    };
    let exrs: Vec<AovFile> = if template.contains("{aov}") {
        job.aovs.iter().map(|a| file(&template.replace("{aov}", a.name()), vec![*a])).collect::<Result<_>>()?
    } else {
        vec![file(&template, job.aovs.clone())?]
    };
    Ok(depth_files(job, output).chain(exrs).collect())
}

/// The job's depth files beside `output` (`NAME.depth.png`, `NAME.depth.npy`): first, since they
/// read the depth layer that an EXR file then takes.
fn depth_files(job: &Job, output: &Path) -> impl Iterator<Item = AovFile> {
    let png = job.depth_png16.map(|scale| (output.with_extension("depth.png"), FileFormat::DepthPng16 { scale }));
    let npy = job.depth_npy.then(|| (output.with_extension("depth.npy"), FileFormat::DepthNpy));
    png.into_iter().chain(npy).map(|(path, format)| AovFile { path, aovs: vec![Aov::Depth], beauty: false, format })
}

/// `template` with `{scene}` (the scene's file stem), `{camera}`, `{index}` (the job's line) filled in
/// (`{frame}` already is).
fn fill(template: &str, scene: &Path, camera: &str, line: usize) -> Result<String> {
    let stem = scene.file_stem().map(|s| file_safe(&s.to_string_lossy())).unwrap_or_else(|| "scene".into());
    let out = template.replace("{scene}", &stem).replace("{camera}", camera).replace("{index}", &line.to_string());
    if let Some(open) = out.find('{').filter(|&i| out[i..].contains('}')) {
        let name: String = out[open..].chars().take_while(|&c| c != '}').chain(['}']).collect();
        return Err(Error::Options(format!(
            "line {line}: `output` has an unknown placeholder {name} (use {{scene}}, {{camera}}, {{frame}}, {{index}})"
        )));
    }
    Ok(out)
}

/// A name from a scene file as part of a file name: path separators and control characters become
/// `_`, so that a camera named `../x` cannot leave the output folder.
fn file_safe(name: &str) -> String {
    let s: String = name.chars().map(|c| if c == '/' || c == '\\' || c.is_control() { '_' } else { c }).collect();
    if s.is_empty() || s == "." || s == ".." {
        "_".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::manifest::{parse, JobSpec};

    fn jobs(text: &str) -> Vec<Job> {
        parse(text, &JobSpec::default(), Path::new("/j"), "jobs").unwrap()
    }

    #[test]
    fn cameras_all_and_orbits_expand_and_fill_their_templates() {
        let j = jobs(concat!(
            "{\"scene\": \"a.gltf\", \"output\": \"out/{scene}-{camera}.png\", \"camera\": \"all\"}\n",
            "{\"scene\": \"b.glb\", \"output\": \"out/{scene}-{camera}-{index}.png\", \"orbit\": {\"count\": 12, \"elevation\": 0.3}}\n",
            "{\"scene\": \"c.gltf\", \"output\": \"out/{scene}.png\", \"camera\": \"../../etc\"}\n",
        ));
        let mut asked = Vec::new();
        let images = expand(&j, |p| {
            asked.push(p.to_path_buf());
            Ok(3)
        })
        .unwrap();
        assert_eq!(asked, [PathBuf::from("/j/a.gltf")]);
        assert_eq!(images.len(), 3 + 12 + 1);
        assert_eq!(images[1].output, PathBuf::from("/j/out/a-1.png"));
        assert_eq!(images[3].output, PathBuf::from("/j/out/b-00-2.png"));
        assert_eq!(images[14].camera, CameraPick::Orbit { k: 11, count: 12, elevation: 0.3 });
        assert_eq!(images[15].camera_label, ".._.._etc");
        assert!(images.iter().enumerate().all(|(i, im)| im.index == i));
    }

    #[test]
    fn outputs_that_collide_are_errors_before_rendering() {
        let e = |text: &str| expand(&jobs(text), |_| Ok(2)).unwrap_err().to_string();
        assert!(e("{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"camera\": \"all\"}").contains("put {camera} in it"));
        assert!(e("{\"scene\": \"a.gltf\", \"output\": \"x.png\"}\n{\"scene\": \"b.gltf\", \"output\": \"x.png\"}")
            .contains("line 2: output /j/x.png is also line 1's"));
        assert!(e("{\"scene\": \"a.gltf\", \"output\": \"{time}.png\"}").contains("unknown placeholder {time}"));
    }

    #[test]
    fn outputs_are_compared_as_the_files_they_name() {
        let e = |text: &str| expand(&jobs(text), |_| Ok(1)).unwrap_err().to_string();
        // Through `..` in a folder that does not exist yet.
        let text = "{\"scene\": \"a.gltf\", \"output\": \"o/s.png\"}\n{\"scene\": \"b.gltf\", \"output\": \"o/x/../s.png\"}";
        assert!(e(text).contains("line 2: output /j/o/x/../s.png is also line 1's"), "{}", e(text));
        // Through a linked folder that exists.
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real");
        std::fs::create_dir(&real).unwrap();
        std::os::unix::fs::symlink(&real, dir.path().join("alias")).unwrap();
        let text = format!(
            "{{\"scene\": \"a.gltf\", \"output\": \"{0}/real/s.png\"}}\n{{\"scene\": \"b.gltf\", \"output\": \"{0}/alias/s.png\"}}",
            dir.path().display()
        );
        assert!(e(&text).contains("is also line 1's"), "{}", e(&text));
        // Different files stay apart.
        let text = "{\"scene\": \"a.gltf\", \"output\": \"o/s.png\"}\n{\"scene\": \"b.gltf\", \"output\": \"o/x/s.png\"}";
        assert_eq!(expand(&jobs(text), |_| Ok(1)).unwrap().len(), 2);
    }

    #[test]
    fn images_are_counted_against_the_cap_before_any_is_made() {
        let options = |max_images| ExpandOptions { max_images, ..Default::default() };
        // 10⁹ views would be 10⁹ images in memory: the count alone is an error.
        let j = jobs(concat!(
            "{\"scene\": \"a.gltf\", \"output\": \"a.png\"}\n",
            "{\"scene\": \"b.gltf\", \"output\": \"{camera}.png\", \"orbit\": {\"count\": 1000000000}}\n",
        ));
        let e = expand_with(&j, |_| Ok(1), &options(DEFAULT_MAX_IMAGES)).unwrap_err().to_string();
        assert_eq!(
            e,
            "line 2: the batch reaches 1000000001 images at this job (1000000000 of its own), more than the limit of 1000000"
        );
        // Cameras times frames, summed over the jobs: 3 × 5 + 1 = 16.
        let j = jobs(concat!(
            "{\"scene\": \"a.gltf\", \"output\": \"{camera}-{frame}.png\", \"camera\": \"all\", \"frames\": {\"start\": 0, \"end\": 1, \"fps\": 4}}\n",
            "{\"scene\": \"b.gltf\", \"output\": \"b.png\"}\n",
        ));
        assert_eq!(expand_with(&j, |_| Ok(3), &options(16)).unwrap().images.len(), 16);
        let e = expand_with(&j, |_| Ok(3), &options(15)).unwrap_err().to_string();
        assert!(e.starts_with("line 2: the batch reaches 16 images at this job (1 of its own)"), "{e}");
    }

    #[test]
    fn a_shard_makes_only_its_images_and_still_compares_every_output() {
        let text = "{\"scene\": \"a.gltf\", \"output\": \"{camera}.png\", \"orbit\": {\"count\": 100}}\n";
        let whole = expand(&jobs(text), |_| Ok(1)).unwrap();
        let shard = Shard::parse("3/7").unwrap();
        let part = expand_with(&jobs(text), |_| Ok(1), &ExpandOptions { max_images: 100, shard, host_memory: None }).unwrap();
        assert_eq!(part.total, 100);
        let wanted: Vec<_> = whole.iter().filter(|i| i.index % 7 == 3).map(|i| (i.index, i.output.clone())).collect();
        assert_eq!(part.images.iter().map(|i| (i.index, i.output.clone())).collect::<Vec<_>>(), wanted);
        // An output of another shard's image that collides is an error in every shard.
        let clash = format!("{text}{{\"scene\": \"b.gltf\", \"output\": \"000.png\"}}");
        let e = expand_with(&jobs(&clash), |_| Ok(1), &ExpandOptions { max_images: 101, shard, host_memory: None }).unwrap_err();
        assert!(e.to_string().contains("line 2: output /j/000.png is also line 1's"), "{e}");
    }
}
