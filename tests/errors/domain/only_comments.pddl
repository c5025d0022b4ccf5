; nothing here
;; nor here
