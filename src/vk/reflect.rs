//! The descriptor interface of a SPIR-V module, read from the module itself, and the check that
//! a pipeline layout offers it: every descriptor the shader declares must be bound in the
//! layout at the same set and binding, with the same descriptor type and at least its array
//! length. voxgi checks this for each of its pipelines when it creates them
//! ([`super::pipeline`]), so a binding renumbered or retyped on one side only fails at creation,
//! naming the shader, the set, the binding and both types, instead of reading the wrong resource.

use std::collections::HashMap;

use ash::vk;

use crate::error::{Error, Result};

/// One descriptor a shader declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShaderBinding {
    /// `layout(set = …)`.
    pub set: u32,
    /// `layout(binding = …)`.
    pub binding: u32,
    /// The descriptor type its declaration needs.
    pub kind: vk::DescriptorType,
    /// Array length (1 for a single descriptor).
    pub count: u32,
}

const MAGIC: u32 = 0x0723_0203;
const OP_TYPE_IMAGE: u32 = 25;
const OP_TYPE_SAMPLER: u32 = 26;
const OP_TYPE_SAMPLED_IMAGE: u32 = 27;
const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_RUNTIME_ARRAY: u32 = 29;
const OP_TYPE_STRUCT: u32 = 30;
const OP_TYPE_POINTER: u32 = 32;
const OP_CONSTANT: u32 = 43;
const OP_VARIABLE: u32 = 59;
const OP_DECORATE: u32 = 71;
const DECORATION_BUFFER_BLOCK: u32 = 3;
const DECORATION_BINDING: u32 = 33;
const DECORATION_DESCRIPTOR_SET: u32 = 34;
const STORAGE_UNIFORM_CONSTANT: u32 = 0;
const STORAGE_UNIFORM: u32 = 2;
const STORAGE_STORAGE_BUFFER: u32 = 12;
const DIM_BUFFER: u32 = 5;
const IMAGE_SAMPLED: u32 = 1;
const IMAGE_STORAGE: u32 = 2;

/// A type the interface needs to know.
#[derive(Clone, Copy)]
enum Type {
    /// Dim and the sampled operand (1 sampled, 2 storage).
    Image {
        dim: u32,
        sampled: u32,
    },
    Sampler,
    SampledImage,
    Array {
        element: u32,
        length: u32,
    },
    RuntimeArray {
        element: u32,
    },
    Struct,
    Pointer {
        pointee: u32,
    },
}

/// The decorations of an id that the interface reads.
#[derive(Clone, Copy, Default)]
struct Decorations {
    set: Option<u32>,
    binding: Option<u32>,
    /// A struct declared as an SSBO in the older form (`Uniform` storage + `BufferBlock`).
    buffer_block: bool,
}

/// Every descriptor `spirv` declares, in declaration order.
pub fn shader_bindings(spirv: &[u8]) -> Result<Vec<ShaderBinding>> {
    let malformed = |what: &str| Error::InvalidArgument(format!("SPIR-V module: {what}"));
    if spirv.len() % 4 != 0 || spirv.len() < 20 {
        return Err(malformed("not a whole number of words, or no header"));
    }
    let words: Vec<u32> = spirv.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    if words[0] != MAGIC {
        return Err(malformed("no SPIR-V magic number"));
    }
    let mut types: HashMap<u32, Type> = HashMap::new();
    let mut constants: HashMap<u32, u32> = HashMap::new();
    let mut decorations: HashMap<u32, Decorations> = HashMap::new();
    let mut variables: Vec<(u32, u32, u32)> = Vec::new();
    let mut at = 5;
    while at < words.len() {
        let (count, opcode) = ((words[at] >> 16) as usize, words[at] & 0xffff);
        if count == 0 || at + count > words.len() {
            return Err(malformed("an instruction runs past the end"));
        }
        let operands = &words[at + 1..at + count];
        let operand = |i: usize| operands.get(i).copied().ok_or_else(|| malformed("an instruction lacks an operand"));
        match opcode {
            OP_TYPE_IMAGE => {
                types.insert(operand(0)?, Type::Image { dim: operand(2)?, sampled: operand(6)? });
            }
            OP_TYPE_SAMPLER => {
                types.insert(operand(0)?, Type::Sampler);
            }
            OP_TYPE_SAMPLED_IMAGE => {
                types.insert(operand(0)?, Type::SampledImage);
            }
            OP_TYPE_ARRAY => {
                types.insert(operand(0)?, Type::Array { element: operand(1)?, length: operand(2)? });
            }
            OP_TYPE_RUNTIME_ARRAY => {
                types.insert(operand(0)?, Type::RuntimeArray { element: operand(1)? });
            }
            OP_TYPE_STRUCT => {
                types.insert(operand(0)?, Type::Struct);
            }
            OP_TYPE_POINTER => {
                types.insert(operand(0)?, Type::Pointer { pointee: operand(2)? });
            }
            // A 32-bit integer constant (array lengths); wider ones carry more words.
            OP_CONSTANT if count == 4 => {
                constants.insert(operand(1)?, operand(2)?);
            }
            OP_VARIABLE => variables.push((operand(0)?, operand(1)?, operand(2)?)),
            OP_DECORATE => {
                let entry = decorations.entry(operand(0)?).or_default();
                match operand(1)? {
                    DECORATION_DESCRIPTOR_SET => entry.set = Some(operand(2)?),
                    DECORATION_BINDING => entry.binding = Some(operand(2)?),
                    DECORATION_BUFFER_BLOCK => entry.buffer_block = true,
                    _ => {}
                }
            }
            _ => {}
        }
        at += count;
    }
    let mut bindings = Vec::new();
    for (pointer, id, storage) in variables {
        let Some(Decorations { set: Some(set), binding: Some(binding), .. }) = decorations.get(&id).copied() else {
            continue;
        };
        if ![STORAGE_UNIFORM_CONSTANT, STORAGE_UNIFORM, STORAGE_STORAGE_BUFFER].contains(&storage) {
            continue;
        }
        let Some(Type::Pointer { pointee, .. }) = types.get(&pointer).copied() else {
            return Err(malformed("a descriptor's variable is not of a pointer type"));
        };
        let (element, count) = match types.get(&pointee).copied() {
            Some(Type::Array { element, length }) => (element, constants.get(&length).copied().unwrap_or(1)),
            Some(Type::RuntimeArray { element }) => (element, 1),
            _ => (pointee, 1),
        };
        let buffer_block = decorations.get(&element).is_some_and(|d| d.buffer_block);
        let kind = match (storage, types.get(&element).copied()) {
            (STORAGE_UNIFORM, Some(Type::Struct)) if buffer_block => vk::DescriptorType::STORAGE_BUFFER,
            (STORAGE_UNIFORM, Some(Type::Struct)) => vk::DescriptorType::UNIFORM_BUFFER,
            (STORAGE_STORAGE_BUFFER, _) => vk::DescriptorType::STORAGE_BUFFER,
            (_, Some(Type::SampledImage)) => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            (_, Some(Type::Sampler)) => vk::DescriptorType::SAMPLER,
            (_, Some(Type::Image { dim: DIM_BUFFER, sampled: IMAGE_STORAGE })) => {
                vk::DescriptorType::STORAGE_TEXEL_BUFFER
            }
            (_, Some(Type::Image { dim: DIM_BUFFER, sampled: IMAGE_SAMPLED })) => {
                vk::DescriptorType::UNIFORM_TEXEL_BUFFER
            }
            (_, Some(Type::Image { sampled: IMAGE_STORAGE, .. })) => vk::DescriptorType::STORAGE_IMAGE,
            (_, Some(Type::Image { .. })) => vk::DescriptorType::SAMPLED_IMAGE,
            _ => return Err(malformed("a descriptor of a type voxgi does not bind")),
        };
        bindings.push(ShaderBinding { set, binding, kind, count });
    }
    Ok(bindings)
}

/// Checks that `sets` (each set layout's bindings, in set order) bind every descriptor the
/// shader `name` (`spirv`) declares, naming the first that disagrees.
pub fn check_interface(name: &str, spirv: &[u8], sets: &[&[vk::DescriptorSetLayoutBinding<'_>]]) -> Result<()> {
    for wanted in shader_bindings(spirv)? {
        let declared =
            sets.get(wanted.set as usize).and_then(|bindings| bindings.iter().find(|b| b.binding == wanted.binding));
        let mismatch = match declared {
            None => Some("nothing".to_owned()),
            Some(b) if b.descriptor_type != wanted.kind => Some(format!("{:?}", b.descriptor_type)),
            Some(b) if b.descriptor_count < wanted.count => Some(format!("{} descriptors", b.descriptor_count)),
            Some(_) => None,
        };
        if let Some(declared) = mismatch {
            return Err(Error::ShaderInterface {
                shader: name.to_owned(),
                set: wanted.set,
                binding: wanted.binding,
                shader_wants: if wanted.count > 1 {
                    format!("{} × {:?}", wanted.count, wanted.kind)
                } else {
                    format!("{:?}", wanted.kind)
                },
                layout_has: declared,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders;

    #[test]
    fn the_composite_shader_declares_its_eleven_bindings() {
        let bindings = shader_bindings(shaders::COMPOSITE_COMP).expect("reflect");
        let kinds: Vec<(u32, vk::DescriptorType)> = bindings.iter().map(|b| (b.binding, b.kind)).collect();
        let (uniform, sampled, storage) = (
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            vk::DescriptorType::STORAGE_IMAGE,
        );
        let mut expected = vec![(0, uniform)];
        expected.extend((1..5).map(|b| (b, sampled)));
        expected.extend((5..10).map(|b| (b, storage)));
        expected.push((10, sampled));
        let mut sorted = kinds.clone();
        sorted.sort_by_key(|&(binding, _)| binding);
        assert_eq!(sorted, expected);
        assert!(bindings.iter().all(|b| b.set == 0 && b.count == 1));
    }

    #[test]
    fn a_wrong_binding_is_named() {
        let stage = vk::ShaderStageFlags::COMPUTE;
        // The composite's layout with binding 1 (a sampled image in the shader) a storage image.
        let (sampled, storage) = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::DescriptorType::STORAGE_IMAGE);
        let mut kinds = vec![vk::DescriptorType::UNIFORM_BUFFER, storage, sampled, sampled, sampled];
        kinds.extend([storage; 5]);
        kinds.push(sampled);
        let bindings: Vec<_> =
            (0u32..).zip(kinds).map(|(i, kind)| super::super::pipeline::binding(i, kind, 1, stage)).collect();
        let error = check_interface("composite.comp", shaders::COMPOSITE_COMP, &[&bindings]).expect_err("mismatch");
        let message = error.to_string();
        assert!(message.contains("composite.comp") && message.contains("binding 1"), "{message}");
        assert!(message.contains("COMBINED_IMAGE_SAMPLER") && message.contains("STORAGE_IMAGE"), "{message}");
    }
}
