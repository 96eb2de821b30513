//! The global sparse matrix: its pattern (fixed for a model, so the symbolic LU factorisation is
//! computed once and reused for every Newton iteration and time step) and the faer LU solve.

use std::collections::{BTreeSet, HashMap};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{
    factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu, SymbolicLu,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};

/// Slot indices, into the value array, of the first row of each of the six columns of a 6×6 block
/// (the six rows of a block are contiguous in each column).
pub type BlockSlots = [usize; 6];

/// Column-compressed pattern of the iteration matrix, organised in node blocks plus constraint
/// rows and columns. Unknowns: 6 per node, then one per constraint equation.
#[derive(Debug, Clone)]
pub struct Pattern {
    pub size: usize,
    node_count: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    blocks: HashMap<(usize, usize), BlockSlots>,
}

impl Pattern {
    /// `pairs`: node blocks (i, j) that may be non-zero (both orders are added);
    /// `equation_nodes[k]`: the nodes constraint equation k depends on.
    pub fn new(node_count: usize, pairs: &[(usize, usize)], equation_nodes: &[Vec<usize>]) -> Self {
        let size = 6 * node_count + equation_nodes.len();
        let mut block_set: BTreeSet<(usize, usize)> = (0..node_count).map(|i| (i, i)).collect();
        for &(i, j) in pairs {
            block_set.insert((i, j));
            block_set.insert((j, i));
        }
        // Per column: node blocks by block column, then constraint rows.
        let mut col_blocks: Vec<Vec<usize>> = vec![Vec::new(); node_count];
        for &(i, j) in &block_set {
            col_blocks[j].push(i);
        }
        let mut col_eqs: Vec<Vec<usize>> = vec![Vec::new(); node_count];
        let mut eq_nodes_sorted = Vec::with_capacity(equation_nodes.len());
        for (k, nodes) in equation_nodes.iter().enumerate() {
            let mut n = nodes.clone();
            n.sort_unstable();
            n.dedup();
            for &j in &n {
                col_eqs[j].push(k);
            }
            eq_nodes_sorted.push(n);
        }
        let mut col_ptr = Vec::with_capacity(size + 1);
        let mut row_idx = Vec::new();
        let mut blocks = HashMap::new();
        col_ptr.push(0);
        for j in 0..node_count {
            for c in 0..6 {
                for &i in &col_blocks[j] {
                    let slot = row_idx.len();
                    blocks.entry((i, j)).or_insert([0; 6])[c] = slot;
                    row_idx.extend(6 * i..6 * i + 6);
                }
                for &k in &col_eqs[j] {
                    row_idx.push(6 * node_count + k);
                }
                col_ptr.push(row_idx.len());
            }
        }
        for nodes in &eq_nodes_sorted {
            for &i in nodes {
                row_idx.extend(6 * i..6 * i + 6);
            }
            col_ptr.push(row_idx.len());
        }
        Self {
            size,
            node_count,
            col_ptr,
            row_idx,
            blocks,
        }
    }

    /// Row indices of column `col`.
    pub fn column(&self, col: usize) -> impl Iterator<Item = usize> + '_ {
        self.row_idx[self.col_ptr[col]..self.col_ptr[col + 1]]
            .iter()
            .copied()
    }

    /// Values of column `col` from a value array in this pattern's order.
    pub fn column_values<'v>(
        &self,
        col: usize,
        values: &'v [f64],
    ) -> impl Iterator<Item = f64> + 'v {
        values[self.col_ptr[col]..self.col_ptr[col + 1]]
            .iter()
            .copied()
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    pub fn block(&self, i: usize, j: usize) -> Option<BlockSlots> {
        self.blocks.get(&(i, j)).copied()
    }

    /// Slot of entry (row, col), by binary search in the column.
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let (lo, hi) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[lo..hi]
            .binary_search(&row)
            .ok()
            .map(|p| lo + p)
    }

    /// Slots of constraint equation k's row in the six columns of node j.
    pub fn equation_row_slots(&self, k: usize, j: usize) -> Option<BlockSlots> {
        let row = 6 * self.node_count + k;
        let mut out = [0; 6];
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.slot(row, 6 * j + c)?;
        }
        Some(out)
    }

    /// Slot of node i's first row in constraint equation k's column (rows are contiguous).
    pub fn equation_column_slot(&self, k: usize, i: usize) -> Option<usize> {
        self.slot(6 * i, 6 * self.node_count + k)
    }
}

/// Sparse LU with the symbolic analysis done once per pattern.
pub struct SparseLu {
    symbolic: SymbolicLu<usize>,
    structure: SymbolicSparseColMat<usize>,
    numeric: NumericLu<usize, f64>,
    scratch: MemBuffer,
    factored: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SingularMatrix;

impl SparseLu {
    pub fn new(pattern: &Pattern) -> Self {
        let structure = SymbolicSparseColMat::new_checked(
            pattern.size,
            pattern.size,
            pattern.col_ptr.clone(),
            None,
            pattern.row_idx.clone(),
        );
        // The pattern is valid by construction (sorted, in-range rows), so the analysis cannot fail
        // except by exhausting memory, which is not recoverable here either.
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_lu(structure.as_ref(), params)
            .expect("symbolic LU of a well-formed pattern");
        let par = Par::Seq;
        let req = symbolic
            .factorize_numeric_lu_scratch::<f64>(par, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, par));
        Self {
            symbolic,
            structure,
            numeric: NumericLu::new(),
            scratch: MemBuffer::new(req),
            factored: false,
        }
    }

    /// Numeric factorisation of the matrix with the pattern's structure and these values.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), SingularMatrix> {
        self.factored = false;
        let mat = SparseColMatRef::new(self.structure.as_ref(), values);
        let stack = MemStack::new(&mut self.scratch);
        self.symbolic
            .factorize_numeric_lu(&mut self.numeric, mat, Par::Seq, stack, Default::default())
            .map_err(|_| SingularMatrix)?;
        self.factored = true;
        Ok(())
    }

    /// Solves in place with the last factorisation.
    pub fn solve(&mut self, rhs: &mut [f64]) {
        assert!(self.factored, "solve before a successful factorisation");
        let n = rhs.len();
        let lu = LuRef::<usize, f64>::new_unchecked(&self.symbolic, &self.numeric);
        let stack = MemStack::new(&mut self.scratch);
        let mat = MatMut::from_column_major_slice_mut(rhs, n, 1);
        lu.solve_in_place_with_conj(Conj::No, mat, Par::Seq, stack);
    }
}
