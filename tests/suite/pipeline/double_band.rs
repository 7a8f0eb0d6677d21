//! The double-band renderer: a simulated DMA sink that completes each transfer only when the
//! renderer waits for it receives exactly the tiles (rectangles, order and colours) of the
//! ordinary renderer, for every tile shape; errors stop the frame and give both buffers back.

use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{OriginDimensions, Size};
use embedded_graphics_core::pixelcolor::Rgb565;
use embedded_graphics_core::primitives::Rectangle;
use embedded_graphics_core::Pixel;
use fixel::pipeline::{
    Blocking, Depth16, DoubleBandRenderer, Renderer, Stats, SubPixelBits, TileTransfer,
    TransferError, Viewport,
};
use fixel::scenes::{s1_mvp, sphere_mesh};
use fixel::shade::{GouraudFs, GouraudVs};

/// Tiles S1 frame 0 leaves empty at 32x32.
const SOLID_32X32: u32 = 30;

/// What a display received: each bulk write as its rectangle and colours, in order.
#[derive(Default)]
struct Recorder {
    tiles: Vec<(Rectangle, Vec<Rgb565>)>,
}

impl OriginDimensions for Recorder {
    fn size(&self) -> Size {
        Size::new(320, 240)
    }
}

impl DrawTarget for Recorder {
    type Color = Rgb565;
    type Error = core::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb565>>>(
        &mut self,
        _: I,
    ) -> Result<(), Self::Error> {
        panic!("per-pixel write");
    }

    fn fill_contiguous<I>(&mut self, area: &Rectangle, colors: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Rgb565>,
    {
        self.tiles.push((*area, colors.into_iter().collect()));
        Ok(())
    }

    fn fill_solid(&mut self, area: &Rectangle, color: Rgb565) -> Result<(), Self::Error> {
        let n = (area.size.width * area.size.height) as usize;
        self.tiles.push((*area, vec![color; n]));
        Ok(())
    }
}

/// A DMA channel as the renderer sees one: `start` takes the buffer and returns at once; the
/// bytes "arrive" only in `finish`, read from the buffer the channel still holds. Fails the
/// transfer numbered `fail_at` (counting from 0), if any.
struct SimulatedDma<'b> {
    held: Option<(Rectangle, &'b mut [Rgb565])>,
    received: Recorder,
    starts: u32,
    finishes: u32,
    fail_at: Option<u32>,
    /// Give back a one-colour buffer instead of the one held.
    swap: bool,
}

impl SimulatedDma<'_> {
    fn new() -> Self {
        SimulatedDma {
            held: None,
            received: Recorder::default(),
            starts: 0,
            finishes: 0,
            fail_at: None,
            swap: false,
        }
    }
}

#[derive(Debug, PartialEq)]
struct BusError(u32);

impl<'b> TileTransfer<'b, Rgb565> for SimulatedDma<'b> {
    type Error = BusError;

    fn start(&mut self, area: Rectangle, buffer: &'b mut [Rgb565]) {
        assert!(self.held.is_none(), "two transfers in flight");
        self.starts += 1;
        self.held = Some((area, buffer));
    }

    fn finish(&mut self) -> (&'b mut [Rgb565], Result<(), BusError>) {
        let (area, buffer) = self.held.take().expect("finish without start");
        let n = (area.size.width * area.size.height) as usize;
        let index = self.finishes;
        self.finishes += 1;
        if self.fail_at == Some(index) {
            return (buffer, Err(BusError(index)));
        }
        self.received.tiles.push((area, buffer[..n].to_vec()));
        if self.swap {
            return (&mut buffer[..1], Ok(()));
        }
        (buffer, Ok(()))
    }
}

/// Draws S1 frame 0 (Gouraud) on a tile.
fn s1_gouraud(tile: &mut fixel::pipeline::Tile<'_, Rgb565, Depth16>) {
    let mesh = sphere_mesh().unwrap();
    let vs = GouraudVs {
        mvp: s1_mvp(0, 320, 240).unwrap(),
    };
    tile.draw(&mesh, &vs, &GouraudFs, &Default::default());
}

fn ordinary(tw: u32, th: u32) -> (Recorder, Stats) {
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let n = (tw * th) as usize;
    let (mut color, mut depth) = (vec![Rgb565::default(); n], vec![0u16; n]);
    let mut r =
        Renderer::<Rgb565, Depth16>::new(vp, Size::new(tw, th), &mut color, &mut depth).unwrap();
    let mut rec = Recorder::default();
    r.render(&mut rec, s1_gouraud).unwrap();
    (rec, *r.stats())
}

#[test]
fn a_simulated_dma_sink_receives_the_ordinary_renderers_tiles() {
    for (tw, th) in [
        (320, 240),
        (320, 16),
        (320, 7),
        (240, 16),
        (32, 32),
        (7, 13),
        (1, 240),
    ] {
        let (expected, stats) = ordinary(tw, th);
        let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
        let n = (tw * th) as usize;
        let (mut a, mut b) = (vec![Rgb565::default(); n], vec![Rgb565::default(); n]);
        let mut depth = vec![0u16; n];
        let mut r = DoubleBandRenderer::<Rgb565, Depth16>::new(
            vp,
            Size::new(tw, th),
            &mut a,
            &mut b,
            &mut depth,
        )
        .unwrap();
        let mut dma = SimulatedDma::new();
        // Two frames: the second starts from the buffers the first gave back.
        for frame in 0..2 {
            dma.received.tiles.clear();
            r.render(&mut dma, s1_gouraud).unwrap();
            let what = format!("{tw}x{th} frame {frame}");
            assert_eq!(dma.received.tiles.len(), expected.tiles.len(), "{what}");
            for (i, (got, want)) in dma.received.tiles.iter().zip(&expected.tiles).enumerate() {
                assert_eq!(got.0, want.0, "{what}: tile {i} rectangle");
                assert!(got.1 == want.1, "{what}: tile {i} colours differ");
            }
            let s = r.stats();
            assert_eq!(s.tiles_flushed, stats.tiles_flushed, "{what}");
            assert_eq!(s.tiles_solid, stats.tiles_solid, "{what}");
            assert_eq!(s.fragments_passed, stats.fragments_passed, "{what}");
            assert_eq!(s.triangles_in, stats.triangles_in, "{what}");
            assert_eq!(s.buffer_bytes, n * (2 * 2 + 2), "{what}");
        }
        assert_eq!(dma.starts, 2 * stats.tiles_flushed);
        assert_eq!(dma.finishes, dma.starts);
    }
}

#[test]
fn tiles_nothing_was_drawn_in_arrive_as_the_clear_colour() {
    // 32x32 tiles: the sphere leaves the corner tiles empty. The ordinary renderer flushes them
    // with `fill_solid`; the double-band renderer sends their cleared buffers.
    let (_, stats) = ordinary(32, 32);
    assert_eq!(stats.tiles_solid, SOLID_32X32);
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let n = 32 * 32;
    let (mut a, mut b, mut depth) = (
        vec![Rgb565::default(); n],
        vec![Rgb565::default(); n],
        vec![0u16; n],
    );
    let mut r = DoubleBandRenderer::<Rgb565, Depth16>::new(
        vp,
        Size::new(32, 32),
        &mut a,
        &mut b,
        &mut depth,
    )
    .unwrap();
    r.set_clear_color(Rgb565::new(3, 7, 11));
    let mut dma = SimulatedDma::new();
    r.render(&mut dma, s1_gouraud).unwrap();
    assert_eq!(r.stats().tiles_solid, SOLID_32X32);
    let cleared = dma
        .received
        .tiles
        .iter()
        .filter(|(_, c)| c.iter().all(|c| *c == Rgb565::new(3, 7, 11)))
        .count();
    assert_eq!(cleared as u32, SOLID_32X32);
}

#[test]
fn a_blocking_draw_target_gets_the_same_tiles() {
    let (expected, _) = ordinary(320, 16);
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let n = 320 * 16;
    let (mut a, mut b, mut depth) = (
        vec![Rgb565::default(); n],
        vec![Rgb565::default(); n],
        vec![0u16; n],
    );
    let mut r = DoubleBandRenderer::<Rgb565, Depth16>::new(
        vp,
        Size::new(320, 16),
        &mut a,
        &mut b,
        &mut depth,
    )
    .unwrap();
    let mut sink = Blocking::new(Recorder::default());
    r.render(&mut sink, s1_gouraud).unwrap();
    let got = sink.into_target();
    assert_eq!(got.tiles.len(), expected.tiles.len());
    assert!(got
        .tiles
        .iter()
        .zip(&expected.tiles)
        .all(|(g, w)| g.0 == w.0 && g.1 == w.1));
}

#[test]
fn errors_stop_the_frame_and_give_both_buffers_back() {
    let (expected, _) = ordinary(320, 16);
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let n = 320 * 16;
    let (mut a, mut b, mut depth) = (
        vec![Rgb565::default(); n],
        vec![Rgb565::default(); n],
        vec![0u16; n],
    );
    let mut r = DoubleBandRenderer::<Rgb565, Depth16>::new(
        vp,
        Size::new(320, 16),
        &mut a,
        &mut b,
        &mut depth,
    )
    .unwrap();

    // A transfer fails: the frame stops with it, the transfer in flight is finished.
    let mut dma = SimulatedDma::new();
    dma.fail_at = Some(3);
    assert_eq!(
        r.render(&mut dma, s1_gouraud),
        Err(TransferError::Transfer(BusError(3)))
    );
    assert_eq!(dma.starts, dma.finishes);
    assert_eq!(
        dma.starts, 4,
        "tiles 0..=3 were started, tile 4 was drawn but not sent"
    );
    assert_eq!(dma.received.tiles.len(), 3);

    // A draw fails on the sixth tile: the five before it were sent, the fifth finished.
    let mut dma = SimulatedDma::new();
    let mut k = 0;
    let e = r.try_render(&mut dma, |t| {
        k += 1;
        if k == 6 {
            return Err("sort storage full");
        }
        s1_gouraud(t);
        Ok(())
    });
    assert_eq!(e, Err(TransferError::Draw("sort storage full")));
    assert_eq!((dma.starts, dma.finishes), (5, 5));
    assert!(dma
        .received
        .tiles
        .iter()
        .zip(&expected.tiles)
        .all(|(g, w)| g == w));

    // Both buffers are back: the next frame is whole and right.
    let mut dma = SimulatedDma::new();
    r.render(&mut dma, s1_gouraud).unwrap();
    assert_eq!(dma.received.tiles.len(), 15);
    assert!(dma
        .received
        .tiles
        .iter()
        .zip(&expected.tiles)
        .all(|(g, w)| g == w));

    // A sink that gives back a different, short buffer: a typed error, no panic.
    let mut dma = SimulatedDma::new();
    dma.swap = true;
    assert_eq!(
        r.render(&mut dma, s1_gouraud),
        Err(TransferError::BufferSwapped {
            needed: n,
            given: 1
        })
    );
    assert_eq!(dma.starts, dma.finishes);
}

#[test]
fn the_configuration_is_checked_like_the_ordinary_renderers() {
    let vp = Viewport::new(32, 32, SubPixelBits::DEFAULT).unwrap();
    let (mut a, mut b, mut depth) = ([Rgb565::default(); 64], [Rgb565::default(); 63], [0u16; 64]);
    let e = DoubleBandRenderer::<Rgb565, Depth16>::new(
        vp,
        Size::new(32, 2),
        &mut a,
        &mut b,
        &mut depth,
    )
    .unwrap_err();
    assert_eq!(
        e,
        fixel::pipeline::ConfigError::BufferTooSmall {
            needed: 64,
            given: 63
        }
    );
    let e = DoubleBandRenderer::<Rgb565, Depth16>::new(
        vp,
        Size::new(33, 1),
        &mut a,
        &mut b,
        &mut depth,
    )
    .unwrap_err();
    assert!(matches!(e, fixel::pipeline::ConfigError::TileSize { .. }));
}

/// The order of work: a tile's transfer is finished only after the next tile is drawn.
#[test]
fn each_transfer_runs_while_the_next_tile_is_drawn() {
    use std::cell::RefCell;
    #[derive(Debug, PartialEq, Clone, Copy)]
    enum Event {
        Draw(i32),
        Start(i32),
        Finish,
    }
    struct Logged<'l, 'b> {
        log: &'l RefCell<Vec<Event>>,
        held: Option<&'b mut [Rgb565]>,
    }
    impl<'b> TileTransfer<'b, Rgb565> for Logged<'_, 'b> {
        type Error = core::convert::Infallible;
        fn start(&mut self, area: Rectangle, buffer: &'b mut [Rgb565]) {
            self.log.borrow_mut().push(Event::Start(area.top_left.y));
            self.held = Some(buffer);
        }
        fn finish(&mut self) -> (&'b mut [Rgb565], Result<(), Self::Error>) {
            self.log.borrow_mut().push(Event::Finish);
            (self.held.take().unwrap(), Ok(()))
        }
    }
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let n = 320 * 80;
    let (mut a, mut b, mut depth) = (
        vec![Rgb565::default(); n],
        vec![Rgb565::default(); n],
        vec![0u16; n],
    );
    let mut r = DoubleBandRenderer::<Rgb565, Depth16>::new(
        vp,
        Size::new(320, 80),
        &mut a,
        &mut b,
        &mut depth,
    )
    .unwrap();
    let log = RefCell::new(Vec::new());
    let mut sink = Logged {
        log: &log,
        held: None,
    };
    r.render(&mut sink, |t| {
        log.borrow_mut().push(Event::Draw(t.rect().top_left.y))
    })
    .unwrap();
    use Event::*;
    assert_eq!(
        log.into_inner(),
        [
            Draw(0),
            Start(0),
            Draw(80),
            Finish,
            Start(80),
            Draw(160),
            Finish,
            Start(160),
            Finish
        ]
    );
}
