//! The suite's validation includes synchronization validation, and it can fail: two passes that
//! write and then read a buffer without declaring it get no barrier from the pass list, and the
//! layer reports the hazard; declared, the same passes are clean.

mod common;

use ash::vk;
use gpu_allocator::MemoryLocation;
use voxgi::vk::{Access, Buffer, PassList, Profiler, Use, record_and_wait};

const BYTES: u64 = 4096;

/// Fills one buffer, then copies it into another, declaring the uses (or not).
fn fill_then_copy(list: &mut PassList<'_>, device: &ash::Device, (source, target): (&Buffer, &Buffer), declare: bool) {
    let (fill_uses, copy_uses) = if declare {
        (
            vec![Use::buffer(source, Access::TransferWrite)],
            vec![Use::buffer(source, Access::TransferRead), Use::buffer(target, Access::TransferWrite)],
        )
    } else {
        (Vec::new(), Vec::new())
    };
    list.pass("fill", &fill_uses, |cmd| {
        // SAFETY: cmd is recording; the buffer is a transfer destination of BYTES bytes.
        unsafe { device.cmd_fill_buffer(cmd, source.raw, 0, BYTES, 7) };
        Ok(())
    })
    .expect("fill");
    list.pass("copy", &copy_uses, |cmd| {
        let region = [vk::BufferCopy { src_offset: 0, dst_offset: 0, size: BYTES }];
        // SAFETY: cmd is recording; both buffers hold BYTES bytes with the transfer usages.
        unsafe { device.cmd_copy_buffer(cmd, source.raw, target.raw, &region) };
        Ok(())
    })
    .expect("copy");
}

#[test]
fn a_missing_barrier_is_reported_and_a_declared_one_is_not() {
    let ctx = common::context();
    let gpu = ctx.gpu();
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let source = Buffer::new(gpu, "hazard source", BYTES, usage, MemoryLocation::GpuOnly).expect("buffer");
    let target = Buffer::new(gpu, "hazard target", BYTES, usage, MemoryLocation::GpuOnly).expect("buffer");
    let mut profiler = Profiler::new(gpu).expect("profiler");

    record_and_wait(gpu, &mut profiler, |list| {
        fill_then_copy(list, &gpu.device, (&source, &target), true);
        Ok(())
    })
    .expect("declared");
    assert_eq!(ctx.validation().errors(), 0, "declared uses get their barrier");

    record_and_wait(gpu, &mut profiler, |list| {
        fill_then_copy(list, &gpu.device, (&source, &target), false);
        Ok(())
    })
    .expect("undeclared");
    let errors = ctx.validation().errors();
    println!("undeclared write-then-read: {errors} validation errors");
    assert!(errors > 0, "synchronization validation did not report the missing barrier");
}
