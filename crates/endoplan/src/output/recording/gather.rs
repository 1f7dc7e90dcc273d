//! Rows given as typed component values ([`Row`]), which [`super::stream::Stream`] either logs at
//! once or gathers per entity and sends as columns: each component's values of all the gathered
//! rows serialized to Arrow once, then partitioned into the rows (`send_columns`).
//!
//! A row is what `RecordingStream::log` of the archetype would log: the same components under
//! the archetype's descriptors (`LineStrips2D::descriptor_strips()`, …), each serialized with the
//! component's own `Loggable::to_arrow`, as the archetype's `with_*` builders do. Serializing once
//! per chunk instead of once per row, and not concatenating thousands of one-row arrays, is what
//! makes the gathered rows cheap ([`super::stream`] says why they are gathered at all).

use std::any::Any;
use std::borrow::Cow;
use std::marker::PhantomData;
use std::sync::Arc;

use rerun::external::arrow::array::{ArrayRef, FixedSizeListArray, Float32Array, ListArray};
use rerun::external::arrow::buffer::{OffsetBuffer, ScalarBuffer};
use rerun::external::arrow::datatypes::{DataType, FieldRef};
use rerun::{Component, ComponentDescriptor, SerializedComponentBatch, SerializedComponentColumn};

/// One component's values: of one row (one length), or of the gathered rows (one length each).
struct Values<C> {
    descriptor: ComponentDescriptor,
    values: Vec<C>,
    lengths: Vec<usize>,
}

/// A component's values of any type, as a row or a column holds them.
trait Part: Any {
    fn descriptor(&self) -> &ComponentDescriptor;
    /// Whether `other` holds the same component, of the same type.
    fn accepts(&self, other: &dyn Part) -> bool;
    /// Moves `other`'s rows to the end of these (nothing if it is not [`Part::accepts`]ed).
    fn append(&mut self, other: &mut dyn Part);
    /// All values as one batch (a single row's components).
    fn batch(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentBatch>;
    /// All values as a column, one list per row.
    fn column(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentColumn>;
}

/// `other` as a `P` when it holds the component of `descriptor` in that type ([`Part::accepts`]).
fn same_part<'a, P: Part + 'static>(descriptor: &ComponentDescriptor, other: &'a mut dyn Part) -> Option<&'a mut P> {
    if other.descriptor() != descriptor {
        return None;
    }
    (other as &mut dyn Any).downcast_mut::<P>()
}

impl<C: Component + Clone + 'static> Part for Values<C> {
    fn descriptor(&self) -> &ComponentDescriptor {
        &self.descriptor
    }

    fn accepts(&self, other: &dyn Part) -> bool {
        other.descriptor() == &self.descriptor && (other as &dyn Any).is::<Self>()
    }

    fn append(&mut self, other: &mut dyn Part) {
        if let Some(o) = same_part::<Self>(&self.descriptor, other) {
            self.values.append(&mut o.values);
            self.lengths.append(&mut o.lengths);
        }
    }

    fn batch(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentBatch> {
        Ok(SerializedComponentBatch::new(C::to_arrow(self.values.into_iter().map(Cow::Owned))?, self.descriptor))
    }

    fn column(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentColumn> {
        let lengths = self.lengths.clone();
        self.batch()?.partitioned(lengths)
    }
}

/// Line strips of `D`-dimensional points (`LineStrip2D`, `LineStrip3D`) as flat coordinates:
/// serialized straight into the component's Arrow layout (a list of fixed-size lists of `D`
/// f32), which is what the component's own `to_arrow` builds, without a `Vec` per strip on the
/// way. Each strip's point count and each row's strip count are kept.
struct Strips<C, const D: usize> {
    descriptor: ComponentDescriptor,
    coords: Vec<f32>,
    points: Vec<usize>,
    lengths: Vec<usize>,
    component: PhantomData<C>,
}

/// The outer and inner fields of `datatype` if it is `List<FixedSizeList<Float32, dim>>` without
/// nulls, the layout of `LineStrip2D` and `LineStrip3D`.
fn strips_layout(datatype: &DataType, dim: usize) -> Option<(FieldRef, FieldRef, i32)> {
    let DataType::List(outer) = datatype else { return None };
    let DataType::FixedSizeList(inner, n) = outer.data_type() else { return None };
    let fits = usize::try_from(*n).ok() == Some(dim) && inner.data_type() == &DataType::Float32 && !inner.is_nullable();
    fits.then(|| (outer.clone(), inner.clone(), *n))
}

impl<C: Component + Clone + From<Vec<[f32; D]>> + 'static, const D: usize> Part for Strips<C, D> {
    fn descriptor(&self) -> &ComponentDescriptor {
        &self.descriptor
    }

    fn accepts(&self, other: &dyn Part) -> bool {
        other.descriptor() == &self.descriptor && (other as &dyn Any).is::<Self>()
    }

    fn append(&mut self, other: &mut dyn Part) {
        if let Some(o) = same_part::<Self>(&self.descriptor, other) {
            self.coords.append(&mut o.coords);
            self.points.append(&mut o.points);
            self.lengths.append(&mut o.lengths);
        }
    }

    fn batch(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentBatch> {
        let Self { descriptor, coords, points, .. } = *self;
        if let Some((outer, inner, n)) = strips_layout(&C::arrow_datatype(), D) {
            let values = Float32Array::new(ScalarBuffer::from(coords), None);
            let fixed = FixedSizeListArray::try_new(inner, n, Arc::new(values), None)?;
            let offsets = OffsetBuffer::<i32>::from_lengths(points.iter().copied());
            let array: ArrayRef = Arc::new(ListArray::try_new(outer, offsets, Arc::new(fixed), None)?);
            return Ok(SerializedComponentBatch::new(array, descriptor));
        }
        // Another layout than the one expected: the component's own serialization.
        let mut rest = coords.chunks_exact(D).map(|p| std::array::from_fn::<f32, D, _>(|i| p[i]));
        let strips: Vec<C> = points.iter().map(|&n| C::from(rest.by_ref().take(n).collect())).collect();
        Ok(SerializedComponentBatch::new(C::to_arrow(strips.into_iter().map(Cow::Owned))?, descriptor))
    }

    fn column(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentColumn> {
        let lengths = self.lengths.clone();
        self.batch()?.partitioned(lengths)
    }
}

/// The components of one row at one entity, in the order given.
pub struct Row {
    path: String,
    parts: Vec<Box<dyn Part>>,
}

impl Row {
    /// An empty row at `path`.
    pub fn new(path: impl Into<String>) -> Self {
        Self { path: path.into(), parts: Vec::new() }
    }

    /// Adds the component `descriptor` with `values` (as the archetype's `with_*` would).
    pub fn with<C: Component + Clone + 'static>(mut self, descriptor: ComponentDescriptor, values: Vec<C>) -> Self {
        let lengths = vec![values.len()];
        self.parts.push(Box::new(Values { descriptor, values, lengths }));
        self
    }

    /// Adds the line-strip component `descriptor` (`LineStrip2D` with `D` = 2, `LineStrip3D` with
    /// 3) with `strips`, as the archetype's `new(strips)` would.
    pub fn with_strips<C, const D: usize>(mut self, descriptor: ComponentDescriptor, strips: &[Vec<[f32; D]>]) -> Self
    where
        C: Component + Clone + From<Vec<[f32; D]>> + 'static,
    {
        let mut coords = Vec::with_capacity(D * strips.iter().map(Vec::len).sum::<usize>());
        for s in strips {
            coords.extend_from_slice(s.as_flattened());
        }
        let points = strips.iter().map(Vec::len).collect();
        let lengths = vec![strips.len()];
        self.parts.push(Box::new(Strips::<C, D> { descriptor, coords, points, lengths, component: PhantomData }));
        self
    }

    /// The entity path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The row's components serialized, as `RecordingStream::log_serialized_batches` takes them.
    pub fn batches(self) -> rerun::SerializationResult<Vec<SerializedComponentBatch>> {
        self.parts.into_iter().map(Part::batch).collect()
    }
}

/// The gathered rows of one entity: their `iteration` values and their components as columns.
pub struct Gathered {
    path: String,
    times: Vec<i64>,
    parts: Vec<Box<dyn Part>>,
}

impl Gathered {
    /// The gathered rows of `row`'s entity, starting with `row` at iteration `k`.
    pub fn new(row: Row, k: i64) -> Self {
        Self { path: row.path, times: vec![k], parts: row.parts }
    }

    /// The entity path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Appends `row` at iteration `k` if it has the same components, in the same order and of the
    /// same types, as the rows gathered; else gives it back (untouched).
    pub fn push(&mut self, mut row: Row, k: i64) -> Result<(), Row> {
        let same = row.path == self.path
            && row.parts.len() == self.parts.len()
            && row.parts.iter().zip(&self.parts).all(|(theirs, mine)| mine.accepts(theirs.as_ref()));
        if !same {
            return Err(row);
        }
        for (mine, theirs) in self.parts.iter_mut().zip(row.parts.iter_mut()) {
            mine.append(theirs.as_mut());
        }
        self.times.push(k);
        Ok(())
    }

    /// The `iteration` values and the component columns, for `send_columns`.
    pub fn columns(self) -> rerun::SerializationResult<(Vec<i64>, Vec<SerializedComponentColumn>)> {
        let columns = self.parts.into_iter().map(Part::column).collect::<Result<Vec<_>, _>>()?;
        Ok((self.times, columns))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::components::{Color, Radius};
    use rerun::external::arrow::array::Array;
    use rerun::LineStrips2D;

    fn row(n: usize) -> Row {
        Row::new("/a")
            .with(LineStrips2D::descriptor_colors(), vec![Color::from_rgb(1, 2, 3); n])
            .with(LineStrips2D::descriptor_radii(), vec![Radius::new_ui_points(1.5)])
    }

    /// Gathered rows come out as one list per row, of each row's own length.
    #[test]
    fn gathered_rows_keep_their_lengths() {
        let mut g = Gathered::new(row(2), 4);
        assert!(g.push(row(0), 5).is_ok());
        assert!(g.push(row(3), 7).is_ok());
        let (times, columns) = g.columns().unwrap();
        assert_eq!(times, [4, 5, 7]);
        let colors = &columns[0].list_array;
        let lens: Vec<usize> = (0..colors.len()).map(|i| colors.value(i).len()).collect();
        assert_eq!(lens, [2, 0, 3]);
        assert_eq!(columns[1].list_array.len(), 3);
    }

    /// The flat strips serialize to what the SDK's archetype builds from the same strips (the
    /// component's own `to_arrow`): the same descriptor and the same Arrow data, in 2D and 3D,
    /// an empty strip and a row without strips included; gathered, each row's list is its own.
    #[test]
    fn flat_strips_are_the_archetypes_strips() {
        use rerun::components::{LineStrip2D, LineStrip3D};
        use rerun::{AsComponents, LineStrips3D};
        let two: Vec<Vec<[f32; 2]>> = vec![vec![[0.5, -1.0], [2.0, 3.25]], vec![], vec![[7.0, 8.0]]];
        let three: Vec<Vec<[f32; 3]>> = vec![vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.5]]];
        let cases = [
            (
                Row::new("/a").with_strips::<LineStrip2D, 2>(LineStrips2D::descriptor_strips(), &two).batches(),
                LineStrips2D::new(two.clone()).as_serialized_batches(),
            ),
            (
                Row::new("/a").with_strips::<LineStrip3D, 3>(LineStrips3D::descriptor_strips(), &three).batches(),
                LineStrips3D::new(three.clone()).as_serialized_batches(),
            ),
            (
                Row::new("/a").with_strips::<LineStrip2D, 2>(LineStrips2D::descriptor_strips(), &[]).batches(),
                LineStrips2D::new(Vec::<Vec<[f32; 2]>>::new()).as_serialized_batches(),
            ),
        ];
        for (ours, sdk) in cases {
            let (ours, sdk) = (ours.unwrap(), sdk);
            assert_eq!(ours.len(), 1);
            assert_eq!(sdk.len(), 1);
            assert_eq!(ours[0].descriptor, sdk[0].descriptor);
            assert_eq!(ours[0].array.data_type(), sdk[0].array.data_type());
            assert_eq!(ours[0].array.to_data(), sdk[0].array.to_data());
        }
        let strips =
            |s: &[Vec<[f32; 2]>]| Row::new("/a").with_strips::<LineStrip2D, 2>(LineStrips2D::descriptor_strips(), s);
        let mut g = Gathered::new(strips(&two), 0);
        assert!(g.push(strips(&[]), 1).is_ok());
        assert!(g.push(strips(&two[2..]), 2).is_ok());
        let (_, columns) = g.columns().unwrap();
        let list = &columns[0].list_array;
        let rows = [
            LineStrips2D::new(two.clone()),
            LineStrips2D::new(Vec::<Vec<[f32; 2]>>::new()),
            LineStrips2D::new(two[2..].to_vec()),
        ];
        for (i, sdk) in rows.iter().enumerate() {
            assert_eq!(list.value(i).to_data(), sdk.as_serialized_batches()[0].array.to_data(), "row {i}");
        }
    }

    /// A row with other components (or another entity) is refused and given back whole.
    #[test]
    fn a_different_row_is_given_back() {
        let mut g = Gathered::new(row(1), 0);
        let other = Row::new("/a").with(LineStrips2D::descriptor_colors(), vec![Color::from_rgb(0, 0, 0)]);
        let back = g.push(other, 1).err().expect("refused");
        assert_eq!(back.parts.len(), 1);
        assert!(g
            .push(Row::new("/b").with(LineStrips2D::descriptor_colors(), vec![Color::from_rgb(0, 0, 0)]), 1)
            .is_err());
    }
}
