from taopdp.entry import main

main()
