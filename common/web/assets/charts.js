// ERO's graphs of a run, on Chart.js (docs/report.md): the fitness graph (thesis Fig. 2.17),
// the speciation graph (Fig. 2.18), behaviour coverage, final positions (Fig. 4.6) and the
// trajectories of replayed creatures (Fig. 4.3). Each function draws into a <canvas> from the
// run data that ero::web::MakeRunData writes and returns the Chart.
(function (global) {
  'use strict';

  const TEXT = '#e8f1f5';
  const GRID = 'rgba(232, 241, 245, 0.12)';

  function decode(base64) {
    return global.EroReplay.decode(base64);
  }

  function axis(title, extra) {
    return Object.assign({
      type: 'linear',
      title: {display: true, text: title, color: TEXT},
      ticks: {color: TEXT},
      grid: {color: GRID},
    }, extra || {});
  }

  function options(x, y, extra) {
    return Object.assign({
      animation: false,
      responsive: true,
      maintainAspectRatio: false,
      parsing: false,
      scales: {x: x, y: y},
      plugins: {legend: {labels: {color: TEXT}}},
    }, extra || {});
  }

  // Axis bounds that hold every point (Chart.js's own miss some with parsing off).
  function bounds(datasets, key) {
    let lo = Infinity, hi = -Infinity;
    for (const d of datasets) {
      for (const p of d.data) {
        if (p[key] < lo) lo = p[key];
        if (p[key] > hi) hi = p[key];
      }
    }
    if (!isFinite(lo)) return {};
    const pad = Math.max(0.5, 0.03 * (hi - lo));
    return {min: Math.floor(lo - pad), max: Math.ceil(hi + pad)};
  }

  function series(xs, ys) {
    return xs.map((x, i) => ({x: x, y: ys[i]}));
  }

  // Fig. 2.17: every individual a faint red mark, the best of each generation joined in blue.
  // Individuals at one place (the same generation, fitness within 1/1000 of the range) are one
  // mark, as dark as their semi-transparent marks would be on top of each other ("the darkness
  // of red represents the number of individuals at the same position"), so that 45 000
  // individuals are a few thousand marks to draw. Each mark: {x, y: its first individual's,
  // n: how many}.
  function fitness(canvas, run) {
    const g = run.generations;
    const generation = decode(run.individuals.generation);
    const value = decode(run.individuals.fitness);
    let lo = Infinity, hi = -Infinity;
    for (const v of value) {
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
    const step = hi > lo ? (hi - lo) / 1000 : 1;
    const bins = new Map();
    const marks = [];
    for (let i = 0; i < generation.length; ++i) {
      const key = generation[i] * 2000 + Math.round((value[i] - lo) / step);
      const mark = bins.get(key);
      if (mark) {
        ++mark.n;
      } else {
        const m = {x: generation[i], y: value[i], n: 1};
        bins.set(key, m);
        marks.push(m);
      }
    }
    // Marks of 1, 2, 3-4, 5-8, ... individuals: one dataset each, of one shade (Chart.js draws a
    // dataset of one style much faster than points styled one by one).
    const levels = [];
    for (const m of marks) {
      const level = Math.min(6, Math.ceil(Math.log2(m.n)));
      (levels[level] = levels[level] || []).push(m);
    }
    const shade = (level) => 'rgba(230, 60, 50, ' +
      (1 - Math.pow(0.88, Math.pow(2, level))).toFixed(3) + ')';
    const individuals = [];
    levels.forEach((data, level) => {
      if (!data) return;
      individuals.push({label: 'every individual', data: data, pointRadius: 1.5, borderWidth: 0,
                        backgroundColor: shade(level), order: 4});
    });
    if (!individuals.length) individuals.push({label: 'every individual', data: []});
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [
        ...individuals.slice(0, 1),
        {label: 'best of the generation', data: series(g.generation, g.best_fitness),
         showLine: true, pointRadius: 0, borderColor: '#4ea3ff', borderWidth: 2, order: 1},
        {label: 'best so far', data: series(g.generation, g.best_so_far), showLine: true,
         pointRadius: 0, borderColor: '#ffd166', borderDash: [6, 4], borderWidth: 1.5, order: 0},
        {label: 'mean', data: series(g.generation, g.mean_fitness), showLine: true,
         pointRadius: 0, borderColor: '#c9d3d8', borderWidth: 1, order: 2},
        // The integration check of each best (docs/physics.md): its fitness at the finer step.
        {label: 'best at the check\'s finer step', data: run.robustness
           ? series(run.robustness.generation, run.robustness.robust_fitness) : [],
         showLine: true, pointRadius: 2, borderColor: '#7bd389', borderWidth: 1, order: 1},
        ...individuals.slice(1),
      ]},
      options: options(axis('generation'), axis('fitness (' + run.unit + ')'),
                       {plugins: {legend: {labels: {color: TEXT,
                         filter: (item) => item.datasetIndex < (run.robustness ? 5 : 4)}}}}),
    });
  }

  // The bodies a run holds (docs/data.md): the best's parts and the mean, and the shares of the
  // population that are rotors, undulating swimmers, and use reflection and recursion.
  function morphology(canvas, run) {
    const m = run.morphology;
    // (A generation's population: its evaluations over its environments.)
    const environments = (run.environments || ['water']).length;
    const population = (i) => Math.max(1, run.generations.evaluations[i] / environments);
    const share = (column) => m.generation.map((x, i) => ({x: x,
                                                          y: 100 * m[column][i] / population(i)}));
    const line = (label, data, color, axisId, dash) => ({label: label, data: data,
      showLine: true, pointRadius: 0, borderColor: color, borderWidth: 1.5, yAxisID: axisId,
      borderDash: dash || []});
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [
        line('best\'s parts', series(m.generation, m.best_parts), '#4ea3ff', 'parts'),
        line('mean parts', series(m.generation, m.mean_parts), '#c9d3d8', 'parts'),
        line('rotors %', share('rotors'), '#ff6b6b', 'share', [6, 3]),
        line('undulating %', share('undulating'), '#7bd389', 'share', [6, 3]),
        line('reflection %', share('reflecting'), '#ffd166', 'share', [2, 3]),
        line('recursion %', share('recursing'), '#8e7dff', 'share', [2, 3]),
        line('commonest part count %', m.generation.map((x, i) => ({x: x,
          y: 100 * m.modal_parts_share[i]})), '#e0e0e0', 'share', [1, 4]),
      ]},
      options: options(null, null, {scales: {
        x: axis('generation'), parts: {position: 'left', min: 0,
          title: {display: true, text: 'parts', color: TEXT}, ticks: {color: TEXT}},
        share: {position: 'right', min: 0, max: 100, grid: {display: false},
          title: {display: true, text: '% of the population', color: TEXT},
          ticks: {color: TEXT}}},
        plugins: {legend: {labels: {color: TEXT}}}}),
    });
  }

  // A grey of its own for each species (the thesis's random darkness, but the same every time).
  function grey(id) {
    const h = Math.sin(id * 12.9898) * 43758.5453;
    const shade = Math.round(70 + 150 * (h - Math.floor(h)));
    return 'rgb(' + shade + ',' + shade + ',' + shade + ')';
  }

  // Fig. 2.18: one row per generation (from the top), the population split into its species,
  // oldest on the left, new species appearing on the right. Each species holds only the rows it
  // lives in (a run has hundreds of species, each alive in a few generations).
  function speciation(canvas, run) {
    const s = run.species;
    const generations = run.generations.generation.length;
    const ids = [...new Set(s.species)].sort((a, b) => a - b);
    const index = new Map(ids.map((id, i) => [id, i]));
    const rows = ids.map(() => []);
    const totals = new Array(generations).fill(0);
    for (let i = 0; i < s.species.length; ++i) {
      if (s.generation[i] >= generations) continue;
      rows[index.get(s.species[i])].push({x: s.size[i], y: s.generation[i]});
      totals[s.generation[i]] += s.size[i];
    }
    const labels = run.generations.generation;
    return new Chart(canvas, {
      type: 'bar',
      data: {
        labels: labels,
        datasets: ids.map((id, i) => ({
          label: 'species ' + id, data: rows[i], backgroundColor: grey(id),
          borderWidth: 0, barPercentage: 1.0, categoryPercentage: 1.0,
        })),
      },
      options: {
        animation: false, responsive: true, maintainAspectRatio: false, indexAxis: 'y',
        scales: {
          x: axis('individuals', {stacked: true, max: Math.max(1, ...totals)}),
          y: {type: 'category', stacked: true, title: {display: true, text: 'generation',
              color: TEXT}, ticks: {color: TEXT, autoSkip: true}, grid: {display: false}},
        },
        plugins: {legend: {display: false}},
      },
    });
  }

  // Behaviour coverage: the 1 m cells of final positions reached so far (4.3).
  function coverage(canvas, run) {
    const g = run.generations;
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [{label: 'cells reached', data: series(g.generation, g.coverage),
                         showLine: true, pointRadius: 0, borderColor: '#7bd389', borderWidth: 2}]},
      options: options(axis('generation'), axis('1 m cells reached', {min: 0})),
    });
  }

  const EPOCHS = ['#8e7dff', '#4ea3ff', '#3cc7b3', '#9be15d', '#ffd166'];

  // Fig. 4.6: every individual's final position, coloured by when it lived.
  function positions(canvas, run, a, b) {
    const generation = decode(run.individuals.generation);
    const pa = decode(run.individuals[a]);
    const pb = decode(run.individuals[b]);
    const last = Math.max(1, run.generations.generation.length);
    const bins = EPOCHS.map(() => []);
    for (let i = 0; i < generation.length; ++i) {
      const bin = Math.min(EPOCHS.length - 1, Math.floor(generation[i] / last * EPOCHS.length));
      bins[bin].push({x: pa[i], y: pb[i]});
    }
    const size = Math.ceil(last / EPOCHS.length);
    const datasets = bins.map((data, i) => ({
      label: 'generations ' + i * size + '-' + Math.min(last - 1, (i + 1) * size - 1),
      data: data, pointRadius: 1.5, borderWidth: 0, backgroundColor: EPOCHS[i] + '99'}));
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: datasets},
      options: options(axis(a + ' (m)', bounds(datasets, 'x')),
                       axis(b + ' (m)', bounds(datasets, 'y'))),
    });
  }

  // Fig. 4.3: the centre of mass of each replayed creature over its test.
  function trajectories(canvas, replays, a, b) {
    const axes = {x: 0, y: 1, z: 2};
    const datasets = replays.map((r, i) => {
        const com = decode(r.data.centre_of_mass);
        const points = [];
        for (let f = 0; f + 2 < com.length; f += 3) {
          points.push({x: com[f + axes[a]], y: com[f + axes[b]]});
        }
        return {label: 'best of generation ' + r.generation, data: points, showLine: true,
                pointRadius: 0, borderWidth: 2,
                borderColor: EPOCHS[Math.min(EPOCHS.length - 1, Math.floor(i * EPOCHS.length / replays.length))]};
    });
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: datasets},
      options: options(axis(a + ' (m)', bounds(datasets, 'x')),
                       axis(b + ' (m)', bounds(datasets, 'y'))),
    });
  }

  // Fig. 2.15: how many tasks the workers computed at once over time, and how many waited.
  function efficiency(canvas, activity) {
    const seconds = activity.map((a) => Number(a.seconds || 0));
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [
        {label: 'tasks in flight', data: series(seconds, activity.map((a) => Number(a.in_flight || 0))),
         showLine: true, pointRadius: 0, borderColor: '#4ea3ff', borderWidth: 1.5, stepped: true},
        {label: 'tasks queued', data: series(seconds, activity.map((a) => Number(a.queued || 0))),
         showLine: true, pointRadius: 0, borderColor: '#c9d3d8', borderWidth: 1, stepped: true},
      ]},
      options: options(axis('seconds since submission'), axis('tasks', {min: 0})),
    });
  }

  // Fig. 2.16: the compatibility distances among the population's individuals, ordered by
  // species; black is 0, bright green 1, each cell a square point. The species' bounds are
  // marked on both axes.
  function compatibility(canvas, map) {
    const rows = map.species.length;
    const bytes = atob(map.distance || '');
    const cells = new Array(rows * rows);
    const colours = new Array(rows * rows);
    for (let i = 0; i < rows; ++i) {
      for (let j = 0; j < rows; ++j) {
        const v = bytes.charCodeAt(i * rows + j);
        cells[i * rows + j] = {x: j, y: i, v: v / 255};
        colours[i * rows + j] = 'rgb(0,' + v + ',0)';
      }
    }
    // Where each species starts, and its id (the thesis's letters).
    const starts = {};
    // (A species too close to the last one labelled stays unlabelled.)
    let labelled = -rows;
    map.species.forEach((s, i) => {
      if ((i === 0 || map.species[i - 1] !== s) && i - labelled >= rows / 30) {
        starts[i] = s;
        labelled = i;
      }
    });
    const side = (chart) => chart.chartArea ? Math.min(chart.chartArea.width, chart.chartArea.height) / rows : 4;
    const ticks = {color: TEXT, autoSkip: false, callback: (v) => 'species ' + starts[v]};
    const range = {min: -0.5, max: rows - 0.5, ticks: ticks, grid: {display: false},
                   afterBuildTicks: (scale) => {
                     scale.ticks = Object.keys(starts).map((v) => ({value: Number(v)}));
                   }};
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [{label: 'distance (black 0, green 1)', data: cells,
        backgroundColor: colours, borderWidth: 0, pointStyle: 'rect',
        radius: (ctx) => side(ctx.chart) / 2 * 1.45, hoverRadius: (ctx) => side(ctx.chart) / 2 * 1.45}]},
      options: options(axis('individual (by species)', range),
                       axis('individual (by species)', Object.assign({reverse: true}, range)),
                       {plugins: {legend: {labels: {color: TEXT}}, tooltip: {callbacks: {
                         label: (item) => 'species ' + map.species[item.raw.y] + ' / ' +
                           map.species[item.raw.x] + ': ' + item.raw.v.toFixed(3)}}}}),
    });
  }

  global.EroCharts = {fitness, morphology, speciation, coverage, positions, trajectories, efficiency,
                      compatibility};
})(typeof window !== 'undefined' ? window : this);
