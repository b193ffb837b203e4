// The book's live demos: each <div class="quadflat-demo" data-preset="NAME"> (with
// data-set="PATH=VALUE;…" overrides, or data-scenario="…", a `#scenario=` link's value)
// becomes the browser playground in an
// iframe, opened on that preset, when it scrolls into view or is clicked. Pages with
// several demos therefore open as fast as pages with none. The playground is the page
// the book ships beside (dist/index.html; the book is dist/docs/).
(() => {
  const root = typeof path_to_root === 'string' ? path_to_root : '';
  const start = (div) => {
    if (div.dataset.started) return;
    div.dataset.started = 'yes';
    const frame = document.createElement('iframe');
    // data-set="PATH=VALUE;PATH=VALUE": the command line's --set overrides, in the link.
    const sets = (div.dataset.set ?? '').split(';').filter((a) => a.trim() !== '')
      .map((a) => `&set=${encodeURIComponent(a.trim())}`).join('');
    const hash = div.dataset.scenario ? `#scenario=${div.dataset.scenario}` : `#preset=${div.dataset.preset}${sets}`;
    frame.src = `${root}../index.html?backend=${div.dataset.backend ?? 'auto'}${hash}`;
    frame.title = div.dataset.title ?? 'the quadflat playground';
    frame.className = 'quadflat-demo-frame';
    div.replaceChildren(frame);
  };
  const seen = new IntersectionObserver((entries) => {
    for (const e of entries) if (e.isIntersecting) { seen.unobserve(e.target); start(e.target); }
  }, { rootMargin: '200px' });
  for (const div of document.querySelectorAll('.quadflat-demo')) {
    const note = document.createElement('button');
    note.type = 'button';
    note.className = 'quadflat-demo-start';
    note.textContent = `▶ ${div.dataset.title ?? div.dataset.preset} (live: starts when in view, or click)`;
    note.addEventListener('click', () => start(div));
    div.replaceChildren(note);
    seen.observe(div);
  }
})();
