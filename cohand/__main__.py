from cohand.cli import main

raise SystemExit(main())
