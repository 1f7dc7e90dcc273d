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

impl<C: Component + Clone + 'static> Part for Values<C> {
    fn descriptor(&self) -> &ComponentDescriptor {
        &self.descriptor
    }

    fn accepts(&self, other: &dyn Part) -> bool {
        other.descriptor() == &self.descriptor && (other as &dyn Any).is::<Self>()
    }

    fn append(&mut self, other: &mut dyn Part) {
        if other.descriptor() != &self.descriptor {
            return;
        }
        if let Some(o) = (other as &mut dyn Any).downcast_mut::<Self>() {
            self.values.append(&mut o.values);
            self.lengths.append(&mut o.lengths);
        }
    }

    fn batch(self: Box<Self>) -> rerun::SerializationResult<SerializedComponentBatch> {
        Ok(SerializedComponentBatch::new(
            C::to_arrow(self.values.iter().map(std::borrow::Cow::Borrowed))?,
            self.descriptor,
        ))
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
