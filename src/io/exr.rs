//! OpenEXR files of several layers: writing the pipeline's, and reading any one layer of a
//! user's (parts, and channel-name prefixes within a part, as the OpenEXR layer convention has
//! them).

use super::MAX_IMAGE_SIDE;
use crate::error::{Error, Result};
use std::path::Path;

/// A named EXR layer: its name and its `(channel name, band)` pairs.
pub type NamedLayer<'a> = (String, Vec<(&'a str, &'a ndarray::Array2<f64>)>);

/// One multi-layer OpenEXR file (f32): each `(layer name, [(channel name, band)])`, readable by
/// any OpenEXR tool. All bands must have one size.
pub fn multilayer_exr(layers: &[NamedLayer]) -> crate::Result<Vec<u8>> {
    use exr::prelude::*;
    let (h, w) = layers
        .first()
        .and_then(|l| l.1.first())
        .map(|c| c.1.dim())
        .ok_or_else(|| crate::Error::invalid("layers", "[]", "at least one layer with a channel"))?;
    check_f32_range(layers)?;
    let flat = |a: &ndarray::Array2<f64>| FlatSamples::F32(a.iter().map(|v| *v as f32).collect());
    let exr_layers: Vec<exr::image::Layer<AnyChannels<FlatSamples>>> = layers
        .iter()
        .map(|(name, channels)| {
            let mut list = SmallVec::new();
            for (label, data) in channels {
                list.push(AnyChannel::new(*label, flat(data)));
            }
            exr::image::Layer::new(
                (w, h),
                LayerAttributes::named(name.as_str()),
                Encoding::FAST_LOSSLESS,
                AnyChannels::sort(list),
            )
        })
        .collect();
    let image = Image::from_layers(ImageAttributes::new(IntegerBounds::from_dimensions((w, h))), exr_layers);
    let mut buf = std::io::Cursor::new(vec![]);
    image
        .write()
        .to_buffered(&mut buf)
        .map_err(|e| crate::Error::Unsupported(format!("EXR encoding: {e}")))?;
    Ok(buf.into_inner())
}

/// Refuses a value that f32 cannot hold (it would be written as ±∞) or a NaN, naming the layer
/// and channel: OpenEXR stores f32, and a scene lit a billion billion billion times brighter
/// than f32's range is bad input, not a file of infinities. Depth (`Z`) may be +∞ where nothing
/// was hit, the documented encoding.
fn check_f32_range(layers: &[NamedLayer]) -> Result<()> {
    for (name, channels) in layers {
        for (label, data) in channels {
            let depth = *label == "Z";
            if let Some(v) = data
                .iter()
                .find(|v| v.is_nan() || (v.abs() > f32::MAX as f64 && !(depth && **v == f64::INFINITY)))
            {
                let field = if name.is_empty() {
                    label.to_string()
                } else {
                    format!("{name}.{label}")
                };
                return Err(Error::invalid(
                    field,
                    format!("{v:e}"),
                    "values within OpenEXR's f32 range (|x| ≤ 3.4e38): light colours, material \
                     coefficients or texels that large overflow it",
                ));
            }
        }
    }
    Ok(())
}

/// The first four bytes of every OpenEXR file.
pub(crate) const MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// One layer of an OpenEXR file: its name (`part` or `part.prefix`, `""` for an unnamed single
/// layer) and its channels by base name (`R`, `G`, `B`, `A`, `Y`, …), as f64 in row order.
pub(crate) struct ExrLayer {
    pub name: String,
    pub size: (usize, usize),
    pub channels: Vec<(String, Vec<f64>)>,
}

/// Reads every layer of the OpenEXR file at `path`, checking each part's size in its header
/// before any pixel is read (a header may claim any size).
pub(crate) fn read_layers(path: &Path) -> Result<Vec<ExrLayer>> {
    use ::exr::prelude::{ReadChannels, ReadLayers};
    let bad =
        |e: ::exr::error::Error| Error::invalid("input", path.display(), format!("a readable OpenEXR file ({e})"));
    let meta = ::exr::meta::MetaData::read_from_file(path, false).map_err(bad)?;
    let mut bytes = 0.0;
    for h in &meta.headers {
        // Per channel and pixel: the file's f32 (or f16/u32) samples, the f64 copy, the band.
        bytes += h.layer_size.width() as f64 * h.layer_size.height() as f64 * h.channels.list.len() as f64 * 20.0;
        let (w, ht) = (h.layer_size.width(), h.layer_size.height());
        if h.deep || w == 0 || ht == 0 || w > MAX_IMAGE_SIDE as usize || ht > MAX_IMAGE_SIDE as usize {
            let what = if h.deep {
                "deep data".to_string()
            } else {
                format!("{w}×{ht}")
            };
            return Err(Error::invalid(
                "input",
                format!("{} ({what})", path.display()),
                format!("flat OpenEXR parts with sides in 1..={MAX_IMAGE_SIDE}"),
            ));
        }
    }
    crate::budget::check("input", path.display(), bytes)?;
    let image = ::exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(bad)?;
    let mut layers: Vec<ExrLayer> = vec![];
    for part in &image.layer_data {
        let part_name = part.attributes.layer_name.as_ref().map(|t| t.to_string());
        let size = (part.size.width(), part.size.height());
        for channel in &part.channel_data.list {
            let full = channel.name.to_string();
            let (prefix, base) = match full.rsplit_once('.') {
                Some((p, b)) => (Some(p.to_string()), b.to_string()),
                None => (None, full.clone()),
            };
            let name = match (&part_name, prefix) {
                (Some(p), Some(q)) => format!("{p}.{q}"),
                (Some(p), None) => p.clone(),
                (None, Some(q)) => q,
                (None, None) => String::new(),
            };
            let values: Vec<f64> = match &channel.sample_data {
                ::exr::prelude::FlatSamples::F16(v) => v.iter().map(|x| x.to_f64()).collect(),
                ::exr::prelude::FlatSamples::F32(v) => v.iter().map(|x| *x as f64).collect(),
                ::exr::prelude::FlatSamples::U32(v) => v.iter().map(|x| *x as f64).collect(),
            };
            match layers.iter_mut().find(|l| l.name == name) {
                Some(l) => l.channels.push((base, values)),
                None => layers.push(ExrLayer {
                    name,
                    size,
                    channels: vec![(base, values)],
                }),
            }
        }
    }
    Ok(layers)
}

/// The channels of a layer that make a picture.
pub(crate) struct PictureChannels<'a> {
    /// R, G, B, or Y alone.
    pub colour: Vec<&'a [f64]>,
    /// A, if present.
    pub alpha: Option<&'a [f64]>,
}

impl ExrLayer {
    /// The colour channels (R, G, B, or Y alone) and alpha, if the layer has them.
    pub(crate) fn picture_channels(&self) -> Option<PictureChannels<'_>> {
        let get = |n: &str| {
            self.channels
                .iter()
                .find(|c| c.0.eq_ignore_ascii_case(n))
                .map(|c| c.1.as_slice())
        };
        let colour = match (get("R"), get("G"), get("B"), get("Y")) {
            (Some(r), Some(g), Some(b), _) => vec![r, g, b],
            (_, _, _, Some(y)) => vec![y],
            _ => return None,
        };
        Some(PictureChannels {
            colour,
            alpha: get("A"),
        })
    }
}
