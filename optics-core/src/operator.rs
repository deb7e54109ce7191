//! The [`Operator`] trait: everything that maps a [`Wavefront`] on one [`Grid`] to a wavefront on
//! another, with its adjoint; [`Element`]s (operators whose grids are equal, acting in place);
//! and [`System`], an ordered list of operators that reads like the optical layout.
//!
//! The model is HCIPy's: every optic, propagators included, has `forward` and `backward`, and
//! `backward` is the adjoint (`<A x, y> = <x, A* y>`, tested for every operator in the
//! workspace), so Jacobians and interaction matrices follow from the model. The scratch habit is
//! RustFFT's and faer's: [`Operator::forward_into`] / [`Operator::backward_into`] take an
//! explicit, reusable [`Scratch`] made once by [`Operator::make_scratch`] (sized by
//! [`Operator::scratch_bytes`]) and never allocate once their output buffer has the right size;
//! the allocating [`Operator::forward`] / [`Operator::backward`] are conveniences that give the
//! same numbers.
//!
//! The wavelength travels with the wavefront: an operator's output has its input's wavelength,
//! and wavelength-dependent optics (phase elements defined by an optical path difference,
//! propagators onto a focal grid fixed in angle) read it from there.

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::wavefront::Wavefront;
use std::any::Any;

/// Working memory of one operator (or of a whole [`System`]), made once by
/// [`Operator::make_scratch`] and passed to every `forward_into` / `backward_into` call.
///
/// It holds whatever buffers the operator that made it needs (an FFT's column blocks, an MFT's
/// intermediate product, a system's ping-pong wavefronts); passing a scratch made by another
/// operator type is an error, not undefined behaviour.
#[derive(Default)]
pub struct Scratch {
    slot: Option<Box<dyn Any + Send>>,
}

impl Scratch {
    /// An empty scratch, for operators that need none (masks, phase elements).
    pub fn none() -> Self {
        Self::default()
    }

    /// A scratch holding `buffers`, the operator's own scratch type.
    pub fn new<T: Any + Send>(buffers: T) -> Self {
        Self {
            slot: Some(Box::new(buffers)),
        }
    }

    /// The buffers as the operator's own type; errors naming `context` if this scratch was made
    /// by a different operator type.
    pub fn get_mut<T: Any>(&mut self, context: &'static str) -> Result<&mut T> {
        self.slot
            .as_mut()
            .and_then(|b| b.downcast_mut::<T>())
            .ok_or(Error::ScratchMismatch { context })
    }
}

impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scratch")
            .field("holds_buffers", &self.slot.is_some())
            .finish()
    }
}

/// A linear map between two sampled planes and its adjoint.
///
/// `forward_into` reads `input` (on [`Operator::input_grid`]) and writes `output`, which is
/// re-targeted to [`Operator::output_grid`] and the input's wavelength (reusing its allocation:
/// no allocation once it has the right size). `backward_into` is the adjoint, from the output
/// grid back to the input grid.
pub trait Operator: Send + Sync {
    /// The grids of the two planes: a `forward` input must live on the first, its output
    /// lives on the second (the adjoint goes the other way).
    fn grids(&self) -> (&Grid, &Grid);

    /// The grid a `forward` input must live on (the first of [`Operator::grids`]).
    fn input_grid(&self) -> &Grid {
        self.grids().0
    }

    /// The grid a `forward` output lives on (the second of [`Operator::grids`]).
    fn output_grid(&self) -> &Grid {
        self.grids().1
    }

    /// Bytes of working memory [`Operator::make_scratch`] allocates (the size query; 0 for
    /// pointwise operators).
    fn scratch_bytes(&self) -> usize {
        0
    }

    /// Allocates the working memory of `forward_into` / `backward_into` (once; reuse it).
    fn make_scratch(&self) -> Scratch {
        Scratch::none()
    }

    /// Applies the operator: `output = A input`. Does not allocate when `output` already has
    /// the output grid's size.
    fn forward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()>;

    /// Applies the adjoint: `output = A* input`, from the output grid to the input grid.
    fn backward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()>;

    /// `A input`, allocating the output and the scratch (same numbers as `forward_into`).
    fn forward(&self, input: &Wavefront) -> Result<Wavefront> {
        let mut output = Wavefront::zeros(*self.output_grid(), input.wavelength())?;
        let mut scratch = self.make_scratch();
        self.forward_into(input, &mut output, &mut scratch)?;
        Ok(output)
    }

    /// `A* input`, allocating the output and the scratch (same numbers as `backward_into`).
    fn backward(&self, input: &Wavefront) -> Result<Wavefront> {
        let mut output = Wavefront::zeros(*self.input_grid(), input.wavelength())?;
        let mut scratch = self.make_scratch();
        self.backward_into(input, &mut output, &mut scratch)?;
        Ok(output)
    }

    /// This operator as an [`Element`] when it can act in place (a [`System`] then skips a
    /// copy); `None` for operators that change the grid.
    fn as_element(&self) -> Option<&dyn Element> {
        None
    }
}

/// An operator whose input and output grids are the same and that acts in place: a mask, a
/// phase element, a DM. Every `Element` is an [`Operator`] (blanket implementation).
pub trait Element: Send + Sync {
    /// The grid the element is sampled on.
    fn grid(&self) -> &Grid;

    /// `wf <- A wf`.
    fn forward_in_place(&self, wf: &mut Wavefront) -> Result<()>;

    /// `wf <- A* wf` (the adjoint).
    fn backward_in_place(&self, wf: &mut Wavefront) -> Result<()>;
}

impl<E: Element> Operator for E {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.grid(), self.grid())
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, _: &mut Scratch) -> Result<()> {
        out.assign_from(input);
        self.forward_in_place(out)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, _: &mut Scratch) -> Result<()> {
        out.assign_from(input);
        self.backward_in_place(out)
    }

    fn as_element(&self) -> Option<&dyn Element> {
        Some(self)
    }
}

/// An ordered list of operators applied in turn (HCIPy's `OpticalSystem`): an optical train
/// reads like its layout. `backward` applies the adjoints in reverse order, so a `System` is
/// itself an [`Operator`] and nests.
///
/// Its scratch holds two ping-pong wavefronts (sized to the largest intermediate grid of the
/// chain: the last operator writes straight into the output) and each
/// operator's own scratch; elements act in place on the current buffer. Each operator's input
/// grid must equal the previous one's output grid (checked when it is added).
pub struct System {
    entrance: Grid,
    operators: Vec<Box<dyn Operator>>,
}

/// Where a [`System`] pass currently holds its field.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Slot {
    Input,
    A,
    B,
}

/// A [`System`]'s scratch: two ping-pong wavefronts and one scratch per operator.
struct SystemScratch {
    a: Wavefront,
    b: Wavefront,
    inner: Vec<Scratch>,
}

impl System {
    /// An empty system whose entrance plane is `entrance` (it maps a wavefront to itself).
    pub fn new(entrance: Grid) -> Self {
        Self {
            entrance,
            operators: Vec::new(),
        }
    }

    /// Appends an operator; its input grid must equal the system's current output grid.
    pub fn push(&mut self, operator: impl Operator + 'static) -> Result<()> {
        self.output_grid().check_same(
            operator.input_grid(),
            "System::push (input grid of the operator)",
        )?;
        self.operators.push(Box::new(operator));
        Ok(())
    }

    /// Builder-style [`System::push`].
    pub fn then(mut self, operator: impl Operator + 'static) -> Result<Self> {
        self.push(operator)?;
        Ok(self)
    }

    /// Number of operators.
    pub fn len(&self) -> usize {
        self.operators.len()
    }

    /// True when the system holds no operator.
    pub fn is_empty(&self) -> bool {
        self.operators.is_empty()
    }

    /// The operators, in order.
    pub fn operators(&self) -> impl Iterator<Item = &dyn Operator> {
        self.operators.iter().map(|o| o.as_ref())
    }

    /// The side of the largest grid the ping-pong buffers hold: the outputs of every operator
    /// but the last (which writes into the caller's output, forward; backward, the first
    /// operator's adjoint does), and at least the entrance side. A coronagraph or propagator
    /// at the end of a pupil-plane chain then costs no image-sized buffer.
    fn largest_side(&self) -> usize {
        let intermediate = self.operators.len().saturating_sub(1);
        self.operators[..intermediate]
            .iter()
            .map(|o| o.output_grid().n())
            .fold(self.entrance.n(), usize::max)
    }

    /// The output of every operator in turn (POPPY's `return_intermediates`): element `k` is
    /// the field after operator `k`, the last one the system's output. Allocating.
    pub fn forward_with_intermediates(&self, input: &Wavefront) -> Result<Vec<Wavefront>> {
        self.entrance
            .check_same(input.grid(), "System::forward input")?;
        let mut planes: Vec<Wavefront> = Vec::with_capacity(self.operators.len());
        for op in &self.operators {
            let next = op.forward(planes.last().unwrap_or(input))?;
            planes.push(next);
        }
        Ok(planes)
    }

    /// One pass in either direction; see [`Operator::forward_into`].
    fn pass(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
        adjoint: bool,
    ) -> Result<()> {
        let s = scratch.get_mut::<SystemScratch>("System")?;
        let count = self.operators.len();
        if count == 0 {
            output.assign_from(input);
            return Ok(());
        }
        let order: Box<dyn Iterator<Item = usize>> = if adjoint {
            Box::new((0..count).rev())
        } else {
            Box::new(0..count)
        };
        let mut at = Slot::Input;
        for (step, k) in order.enumerate() {
            let op = &self.operators[k];
            let last = step + 1 == count;
            if let (Some(el), false, false) = (op.as_element(), at == Slot::Input, last) {
                let wf = if at == Slot::A { &mut s.a } else { &mut s.b };
                if adjoint {
                    el.backward_in_place(wf)?;
                } else {
                    el.forward_in_place(wf)?;
                }
                continue;
            }
            let sc = &mut s.inner[k];
            let apply = |from: &Wavefront, to: &mut Wavefront, sc: &mut Scratch| {
                if adjoint {
                    op.backward_into(from, to, sc)
                } else {
                    op.forward_into(from, to, sc)
                }
            };
            at = match (at, last) {
                (Slot::Input, true) => {
                    apply(input, output, sc)?;
                    Slot::Input
                }
                (Slot::A, true) => {
                    apply(&s.a, output, sc)?;
                    Slot::A
                }
                (Slot::B, true) => {
                    apply(&s.b, output, sc)?;
                    Slot::B
                }
                (Slot::Input, false) => {
                    apply(input, &mut s.a, sc)?;
                    Slot::A
                }
                (Slot::A, false) => {
                    apply(&s.a, &mut s.b, sc)?;
                    Slot::B
                }
                (Slot::B, false) => {
                    apply(&s.b, &mut s.a, sc)?;
                    Slot::A
                }
            };
        }
        Ok(())
    }
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("entrance", &self.entrance)
            .field("operators", &self.operators.len())
            .field("exit", self.output_grid())
            .finish()
    }
}

impl Operator for System {
    fn grids(&self) -> (&Grid, &Grid) {
        (
            &self.entrance,
            self.operators
                .last()
                .map_or(&self.entrance, |o| o.output_grid()),
        )
    }

    fn scratch_bytes(&self) -> usize {
        let side = self.largest_side();
        let buffers = 2 * side * side * std::mem::size_of::<crate::Complex64>();
        buffers
            + self
                .operators
                .iter()
                .map(|o| o.scratch_bytes())
                .sum::<usize>()
    }

    fn make_scratch(&self) -> Scratch {
        let side = self.largest_side();
        // Both buffers are allocated at the largest side once, so re-targeting them to any
        // grid of the chain later never allocates.
        let buffer = || Wavefront::with_capacity(self.entrance, side * side);
        Scratch::new(SystemScratch {
            a: buffer(),
            b: buffer(),
            inner: self.operators.iter().map(|o| o.make_scratch()).collect(),
        })
    }

    fn forward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        self.entrance
            .check_same(input.grid(), "System::forward input")?;
        self.pass(input, output, scratch, false)
    }

    fn backward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        self.output_grid()
            .check_same(input.grid(), "System::backward input")?;
        self.pass(input, output, scratch, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::{AmplitudeMask, PhaseScreen};
    use crate::testkit::inner_product;
    use crate::{Complex64, FftPropagator, MftPropagator};
    use ndarray::Array2;

    fn pseudo_random_field(grid: Grid, seed: u64) -> Wavefront {
        crate::testkit::random_wavefront(grid, 1.6e-6, seed)
    }

    fn coronagraph_like_system() -> System {
        let pupil = Grid::pupil_across(16).unwrap();
        let focal = Grid::focal_centred(12, 0.5).unwrap();
        let phase = Array2::from_shape_fn((16, 16), |(r, c)| 0.05 * r as f64 - 0.02 * c as f64);
        let mask = Array2::from_shape_fn((16, 16), |(r, c)| ((r * 7 + c * 3) % 5) as f64 / 4.0);
        let stop = Array2::from_shape_fn((12, 12), |(r, c)| ((r + 2 * c) % 3) as f64 / 2.0);
        System::new(pupil)
            .then(PhaseScreen::new(pupil, phase).unwrap())
            .unwrap()
            .then(AmplitudeMask::new(pupil, mask).unwrap())
            .unwrap()
            .then(MftPropagator::new(&pupil, &focal).unwrap())
            .unwrap()
            .then(AmplitudeMask::new(focal, stop).unwrap())
            .unwrap()
    }

    #[test]
    fn system_backward_is_the_adjoint_of_forward() {
        // Physics check: <A x, y> = <x, A* y> on random fields, through a chain that changes
        // grid (16 px pupil -> 12 px focal) and holds elements before and after the change.
        let sys = coronagraph_like_system();
        let x = pseudo_random_field(*sys.input_grid(), 3);
        let y = pseudo_random_field(*sys.output_grid(), 4);
        let ax = sys.forward(&x).unwrap();
        let aty = sys.backward(&y).unwrap();
        let (lhs, rhs) = (inner_product(&ax, &y), inner_product(&x, &aty));
        assert!(
            (lhs - rhs).norm() < 1e-12 * lhs.norm().max(1.0),
            "{lhs} vs {rhs}"
        );
    }

    #[test]
    fn system_equals_its_operators_applied_by_hand_and_reuses_scratch() {
        let sys = coronagraph_like_system();
        let x = pseudo_random_field(*sys.input_grid(), 9);
        let planes = sys.forward_with_intermediates(&x).unwrap();
        assert_eq!(planes.len(), 4);
        let mut by_hand = x.clone();
        for op in sys.operators() {
            by_hand = op.forward(&by_hand).unwrap();
        }
        let mut scratch = sys.make_scratch();
        let mut out = Wavefront::zeros(*sys.input_grid(), 1.0).unwrap();
        // Twice with the same scratch and a junk-filled output: the same bytes each time.
        for _ in 0..2 {
            out.field_mut().fill(Complex64::new(f64::NAN, 3.0));
            sys.forward_into(&x, &mut out, &mut scratch).unwrap();
            assert_eq!(out.field(), by_hand.field());
            assert_eq!(out.field(), planes[3].field());
        }
        assert_eq!(out.grid(), sys.output_grid());
        assert_eq!(out.wavelength(), x.wavelength());
    }

    #[test]
    fn mismatched_chains_and_scratches_are_errors() {
        let pupil = Grid::pupil_across(8).unwrap();
        let focal = Grid::focal(32, 0.25).unwrap();
        let fft = FftPropagator::new(&pupil, 32).unwrap();
        let mask = AmplitudeMask::new(pupil, Array2::ones((8, 8))).unwrap();
        let sys = System::new(pupil).then(fft).unwrap();
        assert!(sys.then(mask).is_err());
        let fft = FftPropagator::new(&pupil, 32).unwrap();
        let x = pseudo_random_field(pupil, 1);
        let mut out = Wavefront::zeros(focal, 1.0).unwrap();
        let mut wrong = Scratch::none();
        assert!(matches!(
            fft.forward_into(&x, &mut out, &mut wrong),
            Err(Error::ScratchMismatch { .. })
        ));
    }

    #[test]
    fn empty_system_is_the_identity() {
        let pupil = Grid::pupil_across(6).unwrap();
        let sys = System::new(pupil);
        let x = pseudo_random_field(pupil, 5);
        assert_eq!(sys.forward(&x).unwrap().field(), x.field());
        assert_eq!(sys.backward(&x).unwrap().field(), x.field());
    }
}
